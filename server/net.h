#pragma once
// The network side of guidanced, after Beast's chat-multi example: a listener accepting connections,
// an http_session per connection (keep-alive, limits, timeouts) that calls the pure HandleRequest or
// upgrades to a ws_session, and the Hub (chat-multi's shared_state) that fans states and images out.
// Every session runs on its own strand; the Hub copies weak_ptrs under its lock and sends after it.
#include "server/handler.h"
#include "server/protocol.h"

#include <boost/asio/io_context.hpp>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

namespace server {

class WsSession;

// One structured (JSON) log line per call on stderr; thread-safe.
void LogLine(const nlohmann::json& fields);

class Hub {
 public:
  Hub(Context& context, std::function<std::string()> hello, std::function<void(sim::Command)> push);

  // Newest messages; any of them may be null (unchanged since the last call is fine too: sessions drop
  // what they have sent already by pointer identity).
  void Publish(std::shared_ptr<const std::string> state, std::shared_ptr<const std::string> left,
               std::shared_ptr<const std::string> right);
  // Sends a close frame (going away) to every client.
  void CloseAll();
  bool WantsLeft() const { return want_left_.load() > 0; }
  bool WantsRight() const { return want_right_.load() > 0; }

  // For sessions.
  void Join(const std::shared_ptr<WsSession>& session);
  void Leave(WsSession* session);
  void SubscriptionChanged(ImageSubscription before, ImageSubscription after);
  std::string Hello() const { return hello_(); }
  void Push(sim::Command c) const { push_(std::move(c)); }
  Context& context() { return context_; }
  struct Latest {
    std::shared_ptr<const std::string> state, left, right;
  };
  Latest LatestMessages() const;
  bool closing() const { return closing_.load(); }

 private:
  Context& context_;
  std::function<std::string()> hello_;
  std::function<void(sim::Command)> push_;
  mutable std::mutex mutex_;
  std::unordered_map<WsSession*, std::weak_ptr<WsSession>> sessions_;
  Latest latest_;
  std::atomic<int> want_left_{0}, want_right_{0};
  std::atomic<bool> closing_{false};
};

// Opens the listening socket (throws boost::system::system_error when it cannot bind), starts
// accepting and returns the bound port. `stop_accepting` closes the acceptor (on shutdown).
struct ListenerHandle {
  int port = 0;
  std::function<void()> stop_accepting;
};
ListenerHandle StartListener(boost::asio::io_context& ioc, Hub& hub);

}  // namespace server
