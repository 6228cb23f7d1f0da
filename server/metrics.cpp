#include "server/metrics.h"

#include <cstdio>

namespace server {
namespace {

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Latency buckets from 0.1 ms to 2.5 s.
std::vector<double> TimeBuckets() {
  return {0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5};
}

}  // namespace

Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds_(std::move(upper_bounds)), counts_(bounds_.size() + 1, 0) {}

void Histogram::Observe(double value) {
  std::lock_guard lock(mutex_);
  size_t i = 0;
  while (i < bounds_.size() && value > bounds_[i]) ++i;
  ++counts_[i];
  sum_ += value;
  ++count_;
}

void Histogram::Render(const std::string& name, const std::string& help, std::string& out) const {
  std::lock_guard lock(mutex_);
  out += "# HELP " + name + " " + help + "\n# TYPE " + name + " histogram\n";
  unsigned long cumulative = 0;
  for (size_t i = 0; i < bounds_.size(); ++i) {
    cumulative += counts_[i];
    out += name + "_bucket{le=\"" + Fmt(bounds_[i]) + "\"} " + std::to_string(cumulative) + "\n";
  }
  cumulative += counts_.back();
  out += name + "_bucket{le=\"+Inf\"} " + std::to_string(cumulative) + "\n";
  out += name + "_sum " + Fmt(sum_) + "\n";
  out += name + "_count " + std::to_string(count_) + "\n";
}

Metrics::Metrics() : cycle_(TimeBuckets()), planning_(TimeBuckets()) {}

void Metrics::CountRequest(const std::string& route, const std::string& method, int status) {
  std::lock_guard lock(mutex_);
  ++requests_[{route, method, status}];
}

unsigned long Metrics::Requests(const std::string& route, const std::string& method, int status) const {
  std::lock_guard lock(mutex_);
  const auto it = requests_.find({route, method, status});
  return it == requests_.end() ? 0 : it->second;
}

std::string Metrics::Render() const {
  std::string out;
  {
    std::lock_guard lock(mutex_);
    out += "# HELP walkguide_http_requests_total HTTP requests by route, method and status.\n";
    out += "# TYPE walkguide_http_requests_total counter\n";
    for (const auto& [k, n] : requests_) {
      // Routes and methods are from a fixed set chosen by the server, never raw client text.
      out += "walkguide_http_requests_total{route=\"" + std::get<0>(k) + "\",method=\"" + std::get<1>(k) +
             "\",status=\"" + std::to_string(std::get<2>(k)) + "\"} " + std::to_string(n) + "\n";
    }
  }
  const auto gauge = [&](const char* name, const char* help, const char* type, double v) {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n" + name + " " +
           Fmt(v) + "\n";
  };
  gauge("walkguide_ws_clients", "Connected WebSocket clients.", "gauge", static_cast<double>(ws_clients.load()));
  gauge("walkguide_connections", "Open TCP connections.", "gauge", static_cast<double>(connections.load()));
  gauge("walkguide_connections_refused_total", "Connections refused over --max-clients.", "counter",
        static_cast<double>(connections_refused.load()));
  gauge("walkguide_ws_states_sent_total", "state messages written to WebSocket clients.", "counter",
        static_cast<double>(ws_states_sent.load()));
  gauge("walkguide_ws_states_superseded_total", "state messages replaced by a newer one before sending.",
        "counter", static_cast<double>(ws_states_superseded.load()));
  gauge("walkguide_ws_images_sent_total", "Image frames written to WebSocket clients.", "counter",
        static_cast<double>(ws_images_sent.load()));
  gauge("walkguide_ws_dropped_clients_total", "WebSocket clients closed because a write stalled.", "counter",
        static_cast<double>(ws_dropped_clients.load()));
  gauge("walkguide_state_seq", "Sequence number of the latest snapshot.", "gauge",
        static_cast<double>(state_seq.load()));
  gauge("walkguide_step", "Step index of the latest snapshot.", "gauge", static_cast<double>(step.load()));
  cycle_.Render("walkguide_cycle_seconds", "Wall time of one guidance loop cycle (one camera frame).", out);
  planning_.Render("walkguide_planning_seconds", "Planning time reported by the planner per step.", out);
  return out;
}

}  // namespace server
