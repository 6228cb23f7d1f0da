#pragma once
// Test helpers: a real guidanced process on a free loopback port, and small Beast HTTP and WebSocket
// clients with timeouts. Header-only; used by the server tests and the load benchmark.
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace walktest {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

inline std::string TempDir() {
  char tmpl[] = "/tmp/guidanced-test-XXXXXX";
  const char* d = mkdtemp(tmpl);
  if (!d) throw std::runtime_error("mkdtemp failed");
  return d;
}

// A guidanced child process. The constructor waits for its "listening on" line and reads the port.
class Daemon {
 public:
  explicit Daemon(std::vector<std::string> args, std::map<std::string, std::string> env = {},
                  bool expect_start = true) {
    dir_ = TempDir();
    log_path_ = dir_ + "/guidanced.log";
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    if (std::find(args.begin(), args.end(), "--port") == args.end()) {
      args.push_back("--port");
      args.push_back("0");
    }
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      const int err = open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
      dup2(err, 2);
      close(out[0]);
      for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      if (!env.count("WALKGUIDE_TOKEN")) unsetenv("WALKGUIDE_TOKEN");
      std::vector<char*> argv;
      std::string exe = GUIDANCED_PATH;
      argv.push_back(exe.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    out_fd_ = out[0];
    if (!expect_start) return;
    const std::string line = ReadLine(std::chrono::seconds(30));
    const auto colon = line.rfind(':');
    if (line.find("listening on") == std::string::npos || colon == std::string::npos)
      throw std::runtime_error("guidanced did not start: '" + line + "'; log: " + Log());
    port_ = std::stoi(line.substr(colon + 1));
  }
  ~Daemon() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  const std::string& dir() const { return dir_; }
  std::string Log() const {
    std::ifstream in(log_path_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // Reads stdout up to a newline (or EOF / timeout).
  std::string ReadLine(std::chrono::milliseconds timeout) {
    std::string line;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      char c;
      const ssize_t n = read(out_fd_, &c, 1);
      if (n <= 0) break;
      if (c == '\n') break;
      line.push_back(c);
    }
    return line;
  }
  // Sends a signal and waits for the exit status (-1 on timeout).
  int SignalAndWait(int sig, std::chrono::milliseconds timeout) {
    kill(pid_, sig);
    return Wait(timeout);
  }
  int Wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  // Resident set size in kB from /proc.
  long RssKb() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    for (std::string l; std::getline(in, l);)
      if (l.rfind("VmRSS:", 0) == 0) return std::stol(l.substr(6));
    return -1;
  }

 private:
  std::string dir_, log_path_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int port_ = 0;
  bool exited_ = false;
};

struct HttpResult {
  int status = 0;  // 0: no answer (connection refused, closed or timed out)
  std::string body;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string Header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

// Runs the io_context until `done` or the timeout; true when done.
inline bool RunFor(net::io_context& ioc, const bool& done, std::chrono::milliseconds timeout) {
  ioc.restart();
  const auto end = std::chrono::steady_clock::now() + timeout;
  // run_one_for returns after each completed handler, so `done` is seen at once.
  for (auto now = std::chrono::steady_clock::now(); !done && now < end; now = std::chrono::steady_clock::now()) {
    ioc.run_one_for(end - now);
    if (ioc.stopped()) ioc.restart();
  }
  return done;
}

// A keep-alive HTTP/1.1 connection.
class HttpClient {
 public:
  explicit HttpClient(int port) : port_(port), stream_(std::make_unique<beast::tcp_stream>(ioc_)) {}
  bool Connect() {
    beast::error_code ec;
    stream_->socket().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port_)), ec);
    connected_ = !ec;
    return connected_;
  }
  HttpResult Request(const std::string& method, const std::string& target, const std::string& body = "",
                     const std::map<std::string, std::string>& headers = {},
                     std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    HttpResult result;
    if (!connected_ && !Connect()) return result;
    http::request<http::string_body> req{http::string_to_verb(method), target, 11};
    if (req.method() == http::verb::unknown) req.method_string(method);
    req.set(http::field::host, "127.0.0.1:" + std::to_string(port_));
    bool has_ct = false;
    for (const auto& [k, v] : headers) {
      req.set(k, v);
      if (beast::iequals(k, "content-type")) has_ct = true;
    }
    if (!body.empty() && !has_ct) req.set(http::field::content_type, "application/json");
    req.body() = body;
    req.prepare_payload();
    bool done = false;
    beast::error_code err;
    http::async_write(*stream_, req, [&](beast::error_code ec, std::size_t) {
      if (ec) {
        err = ec;
        done = true;
        return;
      }
      http::async_read(*stream_, buffer_, res_, [&](beast::error_code ec2, std::size_t) {
        err = ec2;
        done = true;
      });
    });
    res_ = {};
    if (!RunFor(ioc_, done, timeout) || err) {
      Reset();
      return result;
    }
    result.status = res_.result_int();
    result.body = res_.body();
    for (const auto& f : res_) {
      std::string name(f.name_string());
      for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      result.headers[name] = std::string(f.value());
    }
    if (res_.need_eof()) {
      Reset();
    }
    return result;
  }

 private:
  int port_;
  net::io_context ioc_;
  void Reset() {
    beast::error_code ignored;
    stream_->socket().close(ignored);
    connected_ = false;
    stream_ = std::make_unique<beast::tcp_stream>(ioc_);
    buffer_.clear();
  }
  std::unique_ptr<beast::tcp_stream> stream_;
  beast::flat_buffer buffer_;
  http::response<http::string_body> res_;
  bool connected_ = false;
};

inline HttpResult Http(int port, const std::string& method, const std::string& target, const std::string& body = "",
                       const std::map<std::string, std::string>& headers = {}) {
  HttpClient c(port);
  return c.Request(method, target, body, headers);
}

struct WsMessage {
  bool text = true;
  std::string data;
};

// A WebSocket client; every operation has a timeout.
class WsClient {
 public:
  WsClient() : ws_(ioc_) {}
  // Returns the HTTP status of the handshake answer (101 on success, 0 on no answer).
  int Connect(int port, const std::string& target = "/ws", const std::map<std::string, std::string>& headers = {},
              std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    beast::error_code ec;
    auto& sock = beast::get_lowest_layer(ws_).socket();
    sock.open(tcp::v4(), ec);
    if (small_buffer_) sock.set_option(net::socket_base::receive_buffer_size(4096), ec);
    sock.connect(
        tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)), ec);
    if (ec) return 0;
    ws_.set_option(websocket::stream_base::decorator([headers](websocket::request_type& req) {
      for (const auto& [k, v] : headers) req.set(k, v);
    }));
    ws_.read_message_max(64u << 20);
    bool done = false;
    ws_.async_handshake(handshake_res_, "127.0.0.1:" + std::to_string(port), target,
                        [&](beast::error_code e) {
                          ec = e;
                          done = true;
                        });
    if (!RunFor(ioc_, done, timeout)) return 0;
    open_ = !ec;
    return handshake_res_.result_int();
  }
  bool open() const { return open_; }
  std::optional<WsMessage> Read(std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    if (!open_) return std::nullopt;
    if (!read_pending_) {
      read_pending_ = true;
      read_done_ = false;
      ws_.async_read(buffer_, [this](beast::error_code e, std::size_t) {
        read_ec_ = e;
        read_done_ = true;
      });
    }
    // A read that completed while a write ran is consumed here, not lost to a new read.
    if (!RunFor(ioc_, read_done_, timeout)) return std::nullopt;  // the read stays pending
    read_pending_ = false;
    if (read_ec_) {
      open_ = false;
      last_error_ = read_ec_;
      return std::nullopt;
    }
    WsMessage m{ws_.got_text(), beast::buffers_to_string(buffer_.data())};
    buffer_.consume(buffer_.size());
    return m;
  }
  // Reads until a text message of the given "type" arrives.
  std::optional<std::string> ReadType(const std::string& type, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      auto m = Read(std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()));
      if (!m) return std::nullopt;
      if (m->text && m->data.find("\"type\":\"" + type + "\"") != std::string::npos) return m->data;
    }
    return std::nullopt;
  }
  bool Write(const std::string& text, bool binary = false) {
    if (!open_) return false;
    bool done = false;
    beast::error_code ec;
    ws_.text(!binary);
    ws_.async_write(net::buffer(text), [&](beast::error_code e, std::size_t) {
      ec = e;
      done = true;
    });
    return RunFor(ioc_, done, std::chrono::seconds(5)) && !ec;
  }
  // Writes a message the server is expected to refuse, reading all the while so that its close frame
  // is seen even when the server closes before the write has finished. Returns whether it closed.
  bool WriteUntilClosed(const std::string& text, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    if (!open_) return false;
    bool written = false;
    ws_.text(true);
    ws_.async_write(net::buffer(text), [&](beast::error_code, std::size_t) { written = true; });
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (open_ && std::chrono::steady_clock::now() < end) Read(std::chrono::milliseconds(100));
    RunFor(ioc_, written, std::chrono::seconds(1));
    return !open_ && written;
  }
  websocket::close_reason close_reason() const { return ws_.reason(); }
  beast::error_code last_error() const { return last_error_; }
  // Shrinks the receive buffer so that a client that stops reading fills it quickly.
  void SetSmallReceiveBuffer() { small_buffer_ = true; }

 private:
  net::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  websocket::response_type handshake_res_;
  bool small_buffer_ = false;
  bool open_ = false, read_pending_ = false, read_done_ = false;
  beast::error_code read_ec_, last_error_;
};

}  // namespace walktest
