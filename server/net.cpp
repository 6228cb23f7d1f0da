#include "server/net.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <array>
#include <chrono>
#include <cstdio>
#include <deque>
#include <iostream>
#include <optional>

namespace server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

std::mutex g_log_mutex;

std::chrono::steady_clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Counts one open connection while alive (the --max-clients cap).
struct ConnectionSlot {
  explicit ConnectionSlot(Metrics& m) : metrics(m) { ++metrics.connections; }
  ~ConnectionSlot() { --metrics.connections; }
  ConnectionSlot(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(const ConnectionSlot&) = delete;
  Metrics& metrics;
};

std::string RemoteIp(const beast::tcp_stream& stream) {
  boost::system::error_code ec;
  const auto ep = stream.socket().remote_endpoint(ec);
  return ec ? "?" : ep.address().to_string();
}

// The path without the query (the query may carry the WebSocket token: never log it).
std::string LoggedPath(beast::string_view target) {
  std::string t(target.substr(0, std::min<std::size_t>(target.size(), 200)));
  return t.substr(0, t.find('?'));
}

http::response<http::string_body> MakeResponse(const Response& r, unsigned version, bool keep_alive) {
  http::response<http::string_body> res{static_cast<http::status>(r.status), version};
  res.set(http::field::server, "guidanced");
  if (!r.content_type.empty()) res.set(http::field::content_type, r.content_type);
  for (const auto& [k, v] : r.headers) res.insert(k, v);
  res.keep_alive(keep_alive);
  res.body() = r.body;
  res.prepare_payload();
  return res;
}

Response PlainError(int status, const std::string& code, const std::string& message) {
  Response r;
  r.status = status;
  r.body = ErrorBody(code, message);
  for (auto& h : SecurityHeaders("")) r.headers.push_back(std::move(h));
  return r;
}

}  // namespace

void LogLine(const json& fields) {
  json j = fields;
  j["ts"] = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const std::string line = j.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  std::lock_guard lock(g_log_mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
}

// ---- ws_session ---------------------------------------------------------------------------------
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& socket, Hub& hub, std::shared_ptr<ConnectionSlot> slot, bool authed, std::string ip)
      : ws_(std::move(socket)),
        hub_(hub),
        slot_(std::move(slot)),
        authed_(authed),
        ip_(std::move(ip)),
        throttle_(ws_.get_executor()),
        stall_(ws_.get_executor()),
        auth_timer_(ws_.get_executor()) {
    images_ = ParseImageSubscription(hub_.context().options().default_images).value_or(ImageSubscription::kLeft);
  }
  ~WsSession() {
    hub_.Leave(this);
    if (joined_) {
      hub_.SubscriptionChanged(images_, ImageSubscription::kNone);
      --hub_.context().metrics().ws_clients;
    }
  }

  void Run(http::request<http::string_body> req) {
    const auto& o = hub_.context().options();
    beast::get_lowest_layer(ws_).expires_never();  // the websocket stream has its own timeouts
    websocket::stream_base::timeout t{};
    t.handshake_timeout = Seconds(o.read_timeout_s);
    t.idle_timeout = Seconds(o.idle_timeout_s);
    t.keep_alive_pings = true;
    ws_.set_option(t);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "guidanced"); }));
    ws_.read_message_max(o.ws_message_limit);
    ws_.async_accept(req, beast::bind_front_handler(&WsSession::OnAccept, shared_from_this()));
  }

  // Thread-safe: called by the Hub from the publisher thread.
  void Offer(std::shared_ptr<const std::string> state, std::shared_ptr<const std::string> left,
             std::shared_ptr<const std::string> right) {
    net::post(ws_.get_executor(), [self = shared_from_this(), state = std::move(state), left = std::move(left),
                                   right = std::move(right)]() mutable {
      self->Take(std::move(state), std::move(left), std::move(right));
    });
  }

  void Close() {
    net::post(ws_.get_executor(), [self = shared_from_this()] {
      self->closing_ = true;
      self->MaybeWrite();
    });
  }

 private:
  void OnAccept(beast::error_code ec) {
    if (ec) return;
    if (authed_) {
      Authenticated();
    } else {
      // The token must come as the first message within the read timeout.
      auth_timer_.expires_after(Seconds(hub_.context().options().read_timeout_s));
      auth_timer_.async_wait([self = shared_from_this()](beast::error_code e) {
        if (!e && !self->authed_) self->CloseWith(websocket::close_code::policy_error, "auth timeout");
      });
    }
    DoRead();
  }

  void Authenticated() {
    authed_ = true;
    auth_timer_.cancel();
    joined_ = true;
    ++hub_.context().metrics().ws_clients;
    hub_.SubscriptionChanged(ImageSubscription::kNone, images_);
    control_.push_back(std::make_shared<const std::string>(hub_.Hello()));
    const auto latest = hub_.LatestMessages();
    hub_.Join(shared_from_this());
    Take(latest.state, latest.left, latest.right);
  }

  void DoRead() {
    ws_.async_read(in_, beast::bind_front_handler(&WsSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec) {
      if (ec == websocket::error::message_too_big) {
        CloseWith(websocket::close_code::too_big, "message over the limit");
      }
      return;  // closed, timed out or failed: the session ends when the last handler lets go
    }
    const std::string text = beast::buffers_to_string(in_.data());
    in_.consume(in_.size());
    HandleMessage(ws_.got_text(), text);
    if (!closed_) DoRead();
  }

  void HandleMessage(bool is_text, const std::string& text) {
    if (!is_text) return SendError("bad_request", "binary messages are not accepted");
    const json j = json::parse(text, nullptr, false);
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string())
      return SendError("bad_request", "expected a JSON object with a string \"type\"");
    const std::string type = j["type"].get<std::string>();
    if (type == "auth") {
      if (authed_) return SendError("bad_request", "already authenticated");
      if (!j.contains("token") || !j["token"].is_string() || !hub_.context().TokenMatches(j["token"].get<std::string>())) {
        SendError("unauthorized", "wrong or missing token");
        closing_code_ = websocket::close_code::policy_error;
        closing_ = true;
        return MaybeWrite();
      }
      return Authenticated();
    }
    if (!authed_) {
      SendError("unauthorized", "send {\"type\": \"auth\", \"token\": ...} first");
      closing_code_ = websocket::close_code::policy_error;
      closing_ = true;
      return MaybeWrite();
    }
    if (type == "subscribe") {
      for (const auto& [key, v] : j.items())
        if (key != "type" && key != "images") return SendError("bad_request", "subscribe." + key + ": unknown field");
      if (!j.contains("images") || !j["images"].is_string())
        return SendError("bad_request", "subscribe.images: expected \"none\", \"left\" or \"both\"");
      const auto sub = ParseImageSubscription(j["images"].get<std::string>());
      if (!sub) return SendError("bad_request", "subscribe.images: expected \"none\", \"left\" or \"both\"");
      hub_.SubscriptionChanged(images_, *sub);
      images_ = *sub;
      if (images_ == ImageSubscription::kNone) pending_left_ = pending_right_ = nullptr;
      if (images_ == ImageSubscription::kLeft) pending_right_ = nullptr;
      control_.push_back(std::make_shared<const std::string>(
          json{{"type", "subscribed"}, {"images", Name(images_)}}.dump()));
      return MaybeWrite();
    }
    if (type == "ping") {
      control_.push_back(std::make_shared<const std::string>(json{{"type", "pong"}}.dump()));
      return MaybeWrite();
    }
    SendError("bad_request", "unknown message type '" + type.substr(0, 40) + "'");
  }

  void SendError(const std::string& code, const std::string& message) {
    // Bounded: a client that floods us with bad messages while not reading loses old errors.
    if (control_.size() >= kMaxControl) control_.pop_front();
    control_.push_back(std::make_shared<const std::string>(WsError(code, message)));
    MaybeWrite();
  }

  // On the strand: keeps only the newest of each kind.
  void Take(std::shared_ptr<const std::string> state, std::shared_ptr<const std::string> left,
            std::shared_ptr<const std::string> right) {
    if (!authed_) return;
    auto& m = hub_.context().metrics();
    if (state && state != last_state_) {
      if (pending_state_) ++m.ws_states_superseded;
      pending_state_ = std::move(state);
    }
    if (left && left != last_left_ && images_ != ImageSubscription::kNone) pending_left_ = std::move(left);
    if (right && right != last_right_ && images_ == ImageSubscription::kBoth) pending_right_ = std::move(right);
    MaybeWrite();
  }

  void MaybeWrite() {
    if (writing_ || closed_) return;
    if (!control_.empty()) {
      auto msg = control_.front();
      control_.pop_front();
      return Write(std::move(msg), true, nullptr);
    }
    if (closing_) {
      closed_ = true;
      ws_.async_close(closing_code_, [self = shared_from_this()](beast::error_code) {});
      return;
    }
    if (pending_state_) {
      const auto now = Clock::now();
      const auto period = Seconds(1.0 / hub_.context().options().max_state_hz);
      if (now - last_state_time_ >= period) {
        last_state_time_ = now;
        last_state_ = pending_state_;
        ++hub_.context().metrics().ws_states_sent;
        return Write(std::move(pending_state_), true, nullptr);
      }
      if (!throttle_armed_) {
        throttle_armed_ = true;
        throttle_.expires_at(last_state_time_ + period);
        throttle_.async_wait([self = shared_from_this()](beast::error_code) {
          self->throttle_armed_ = false;
          self->MaybeWrite();
        });
      }
    }
    if (pending_left_) {
      last_left_ = pending_left_;
      ++hub_.context().metrics().ws_images_sent;
      return Write(std::move(pending_left_), false, nullptr);
    }
    if (pending_right_) {
      last_right_ = pending_right_;
      ++hub_.context().metrics().ws_images_sent;
      return Write(std::move(pending_right_), false, nullptr);
    }
  }

  void Write(std::shared_ptr<const std::string> msg, bool text, std::nullptr_t) {
    writing_ = true;
    current_ = std::move(msg);
    ws_.text(text);
    stall_.expires_after(Seconds(hub_.context().options().ws_send_timeout_s));
    stall_.async_wait([self = shared_from_this()](beast::error_code e) {
      if (e || !self->writing_) return;
      // The client stopped reading: drop it rather than hold anything for it.
      ++self->hub_.context().metrics().ws_dropped_clients;
      LogLine({{"event", "ws_drop"}, {"ip", self->ip_}, {"reason", "write stalled"}});
      self->closed_ = true;
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().close(ignored);
    });
    ws_.async_write(net::buffer(*current_), beast::bind_front_handler(&WsSession::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, std::size_t) {
    writing_ = false;
    stall_.cancel();
    current_.reset();
    if (ec) {
      closed_ = true;
      return;
    }
    MaybeWrite();
  }

  void CloseWith(websocket::close_code code, const char*) {
    closing_code_ = code;
    closing_ = true;
    MaybeWrite();
  }

  static constexpr std::size_t kMaxControl = 16;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer in_;
  Hub& hub_;
  std::shared_ptr<ConnectionSlot> slot_;
  bool authed_ = false, joined_ = false;
  std::string ip_;
  ImageSubscription images_ = ImageSubscription::kLeft;
  std::deque<std::shared_ptr<const std::string>> control_;
  std::shared_ptr<const std::string> pending_state_, pending_left_, pending_right_;
  std::shared_ptr<const std::string> last_state_, last_left_, last_right_, current_;
  Clock::time_point last_state_time_{};
  net::steady_timer throttle_, stall_, auth_timer_;
  bool throttle_armed_ = false, writing_ = false, closing_ = false, closed_ = false;
  websocket::close_code closing_code_ = websocket::close_code::going_away;
};

// ---- http_session -------------------------------------------------------------------------------
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, Hub& hub, std::shared_ptr<ConnectionSlot> slot)
      : stream_(std::move(socket)), hub_(hub), slot_(std::move(slot)) {
    ip_ = RemoteIp(stream_);
  }

  void Run() { net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::DoRead, shared_from_this())); }

 private:
  void DoRead() {
    const auto& o = hub_.context().options();
    parser_.emplace();
    parser_->body_limit(o.body_limit);
    parser_->header_limit(static_cast<std::uint32_t>(o.header_limit));
    stream_.expires_after(Seconds(o.read_timeout_s));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, std::size_t) {
    start_ = Clock::now();  // the logged ms are the handling, not a kept-alive connection's idle time
    if (ec == http::error::end_of_stream) return Shutdown();
    if (ec == http::error::body_limit)
      return Fail(413, "payload_too_large",
                  "body over the limit of " + std::to_string(hub_.context().options().body_limit) + " bytes");
    if (ec == http::error::header_limit) return Fail(431, "header_too_large", "request headers over the limit");
    if (ec == beast::error::timeout || ec == net::error::operation_aborted) return;
    if (ec == http::error::partial_message || ec == net::error::connection_reset || ec == net::error::eof) return;
    if (ec) return Fail(400, "bad_request", "malformed HTTP request: " + ec.message());

    auto& req = parser_->get();
    Context& ctx = hub_.context();
    if (websocket::is_upgrade(req) && LoggedPath(req.target()) == "/ws") return Upgrade(parser_->release());

    Request r;
    r.method = std::string(req.method_string());
    r.target = std::string(req.target());
    r.content_type = std::string(req[http::field::content_type]);
    r.authorization = std::string(req[http::field::authorization]);
    r.origin = std::string(req[http::field::origin]);
    r.host = std::string(req[http::field::host]);
    r.client_ip = ip_;
    r.body = std::move(req.body());
    Response res = HandleRequest(r, ctx);
    for (auto& c : res.commands) hub_.Push(std::move(c));
    Log(r.method, req.target(), res.status);
    Send(MakeResponse(res, req.version(), req.keep_alive()));
  }

  void Upgrade(http::request<http::string_body> req) {
    Context& ctx = hub_.context();
    const std::string origin(req[http::field::origin]), host(req[http::field::host]);
    int status = 101;
    Response refusal;
    bool authed = !ctx.TokenRequired();
    const auto token = QueryParam(std::string(req.target()), "token");
    if (!ctx.AllowRate(ip_)) {
      refusal = PlainError(429, "too_many_requests", "rate limit exceeded; slow down");
      status = 429;
    } else if (!ctx.OriginAllowed(origin, host)) {
      refusal = PlainError(403, "forbidden", "Origin not allowed: " + origin.substr(0, 200));
      status = 403;
    } else if (token && ctx.TokenRequired()) {
      if (!ctx.TokenMatches(*token)) {
        refusal = PlainError(401, "unauthorized", "wrong token");
        status = 401;
      } else {
        authed = true;
      }
    }
    ctx.metrics().CountRequest("/ws", "GET", status);
    Log("GET", req.target(), status);
    if (status != 101) return Send(MakeResponse(refusal, req.version(), false));
    std::make_shared<WsSession>(stream_.release_socket(), hub_, std::move(slot_), authed, ip_)->Run(std::move(req));
  }

  void Log(const std::string& method, beast::string_view target, int status) {
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
    LogLine({{"event", "request"}, {"method", method.substr(0, 16)}, {"path", LoggedPath(target)},
             {"status", status}, {"ms", std::round(ms * 1000.0) / 1000.0}, {"ip", ip_}});
  }

  void Fail(int status, const std::string& code, const std::string& message) {
    hub_.context().metrics().CountRequest("unmatched", "other", status);
    LogLine({{"event", "request"}, {"status", status}, {"ip", ip_}, {"error", message}});
    linger_ = true;
    Send(MakeResponse(PlainError(status, code, message), 11, false));
  }

  void Send(http::response<http::string_body> res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    const bool close = sp->need_eof();
    stream_.expires_after(Seconds(hub_.context().options().read_timeout_s));
    http::async_write(stream_, *sp,
                      [self = shared_from_this(), sp, close](beast::error_code ec, std::size_t) {
                        if (ec) return;
                        if (close) return self->Shutdown();
                        self->DoRead();
                      });
  }

  void Shutdown() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    if (linger_) Drain();
  }

  // Lingering close after a refused request (body or headers over the limit, malformed): the client
  // may still be sending; closing with its bytes unread would reset the connection and lose our
  // answer. Read and drop them for a short while, up to a bound.
  void Drain() {
    static constexpr std::size_t kMaxDrain = 64u << 20;
    if (drained_ >= kMaxDrain) return;
    if (drained_ == 0) drain_until_ = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    stream_.expires_at(drain_until_);
    stream_.async_read_some(net::buffer(drain_buf_), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      if (ec) return;
      self->drained_ += n;
      self->Drain();
    });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Hub& hub_;
  std::shared_ptr<ConnectionSlot> slot_;
  std::string ip_;
  Clock::time_point start_;
  bool linger_ = false;
  std::size_t drained_ = 0;
  std::chrono::steady_clock::time_point drain_until_;
  std::array<char, 16384> drain_buf_{};
};

// ---- listener -----------------------------------------------------------------------------------
class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(net::io_context& ioc, Hub& hub) : ioc_(ioc), acceptor_(net::make_strand(ioc)), hub_(hub) {}

  int Open(const std::string& address, int port) {
    const tcp::endpoint ep{net::ip::make_address(address), static_cast<unsigned short>(port)};
    acceptor_.open(ep.protocol());
    acceptor_.set_option(net::socket_base::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen(net::socket_base::max_listen_connections);
    return acceptor_.local_endpoint().port();
  }

  void Accept() {
    acceptor_.async_accept(net::make_strand(ioc_), beast::bind_front_handler(&Listener::OnAccept, shared_from_this()));
  }

  void Stop() {
    net::post(acceptor_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      self->acceptor_.close(ec);
    });
  }

 private:
  void OnAccept(beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted || !acceptor_.is_open()) return;
    if (!ec) {
      Metrics& m = hub_.context().metrics();
      if (m.connections.load() >= hub_.context().options().max_clients) {
        ++m.connections_refused;
        Refuse(std::move(socket));
      } else {
        std::make_shared<HttpSession>(std::move(socket), hub_, std::make_shared<ConnectionSlot>(m))->Run();
      }
    }
    Accept();
  }

  // Over the cap: a short 503 and close, without reading the request.
  void Refuse(tcp::socket socket) {
    auto stream = std::make_shared<beast::tcp_stream>(std::move(socket));
    auto res = std::make_shared<http::response<http::string_body>>(
        MakeResponse(PlainError(503, "unavailable", "too many connections; try again later"), 11, false));
    res->set(http::field::retry_after, "1");
    stream->expires_after(std::chrono::seconds(2));
    http::async_write(*stream, *res, [stream, res](beast::error_code, std::size_t) {
      beast::error_code ignored;
      stream->socket().shutdown(tcp::socket::shutdown_both, ignored);
    });
    hub_.context().metrics().CountRequest("refused", "other", 503);
  }

  net::io_context& ioc_;
  tcp::acceptor acceptor_;
  Hub& hub_;
};

// ---- hub ----------------------------------------------------------------------------------------
Hub::Hub(Context& context, std::function<std::string()> hello, std::function<void(sim::Command)> push)
    : context_(context), hello_(std::move(hello)), push_(std::move(push)) {}

void Hub::Publish(std::shared_ptr<const std::string> state, std::shared_ptr<const std::string> left,
                  std::shared_ptr<const std::string> right) {
  std::vector<std::weak_ptr<WsSession>> copy;
  {
    std::lock_guard lock(mutex_);
    if (state) latest_.state = state;
    if (left) latest_.left = left;
    if (right) latest_.right = right;
    copy.reserve(sessions_.size());
    for (const auto& [p, w] : sessions_) copy.push_back(w);
  }
  for (const auto& w : copy)
    if (auto s = w.lock()) s->Offer(state, left, right);
}

void Hub::CloseAll() {
  closing_ = true;
  std::vector<std::weak_ptr<WsSession>> copy;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [p, w] : sessions_) copy.push_back(w);
  }
  for (const auto& w : copy)
    if (auto s = w.lock()) s->Close();
}

void Hub::Join(const std::shared_ptr<WsSession>& session) {
  std::lock_guard lock(mutex_);
  sessions_[session.get()] = session;
}

void Hub::Leave(WsSession* session) {
  std::lock_guard lock(mutex_);
  sessions_.erase(session);
}

void Hub::SubscriptionChanged(ImageSubscription before, ImageSubscription after) {
  const auto left = [](ImageSubscription s) { return s != ImageSubscription::kNone ? 1 : 0; };
  const auto right = [](ImageSubscription s) { return s == ImageSubscription::kBoth ? 1 : 0; };
  want_left_ += left(after) - left(before);
  want_right_ += right(after) - right(before);
}

Hub::Latest Hub::LatestMessages() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

ListenerHandle StartListener(net::io_context& ioc, Hub& hub) {
  auto listener = std::make_shared<Listener>(ioc, hub);
  ListenerHandle h;
  h.port = listener->Open(hub.context().options().bind, hub.context().options().port);
  hub.context().SetBoundPort(h.port);
  listener->Accept();
  h.stop_accepting = [listener] { listener->Stop(); };
  return h;
}

}  // namespace server
