#pragma once
// Counters and histograms of the daemon, rendered in the Prometheus text format (version 0.0.4).
// Thread-safe: the network threads count requests, the loop thread observes cycle and planning times.
#include <atomic>
#include <map>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

namespace server {

class Histogram {
 public:
  explicit Histogram(std::vector<double> upper_bounds);  // s, ascending
  void Observe(double value);
  // Appends the _bucket/_sum/_count lines of metric `name`.
  void Render(const std::string& name, const std::string& help, std::string& out) const;

 private:
  mutable std::mutex mutex_;
  std::vector<double> bounds_;
  std::vector<unsigned long> counts_;  // per bucket, not cumulative
  double sum_ = 0.0;
  unsigned long count_ = 0;
};

class Metrics {
 public:
  Metrics();
  void CountRequest(const std::string& route, const std::string& method, int status);
  unsigned long Requests(const std::string& route, const std::string& method, int status) const;
  void ObserveCycle(double seconds) { cycle_.Observe(seconds); }
  void ObservePlanning(double seconds) { planning_.Observe(seconds); }

  std::atomic<long> ws_clients{0};
  std::atomic<long> connections{0};          // open TCP connections (HTTP and WebSocket)
  std::atomic<unsigned long> connections_refused{0};  // over --max-clients
  std::atomic<unsigned long> ws_states_sent{0};
  std::atomic<unsigned long> ws_states_superseded{0};  // replaced by a newer one before it could be sent
  std::atomic<unsigned long> ws_images_sent{0};
  std::atomic<unsigned long> ws_dropped_clients{0};    // closed because a write stalled
  std::atomic<unsigned long> state_seq{0};
  std::atomic<long> step{0};

  std::string Render() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, unsigned long> requests_;
  Histogram cycle_, planning_;
};

}  // namespace server
