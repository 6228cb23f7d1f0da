#pragma once
// guidanced's settings: command-line flags (CONTRACT.md section 4 plus the ones below) and the same
// settings as a JSON --config file. Flags given on the command line override the file.
#include <cstddef>
#include <string>
#include <vector>

namespace server {

struct ServerOptions {
  std::string scenario_file;          // --scenario: walk-scenario/1 file; empty = the default shipped scenario
  std::string bind = "127.0.0.1";     // --bind: IPv4 or IPv6 literal
  int port = 8080;                    // --port: 0 = pick a free port (the bound port is printed on stdout)
  std::string web_root;               // --web-root: dashboard files; empty = no static files
  std::string token_file;             // --token-file: first line is the token (else env WALKGUIDE_TOKEN)
  double speed = 1.0;                 // --speed: sim time per wall time; 0 = as fast as it can
  std::string config_file;            // --config: JSON file with any of these settings
  std::vector<std::string> allow_origins;  // --allow-origin (repeatable): extra Origins allowed for /ws and mutations
  int max_clients = 64;               // --max-clients: open connections (HTTP + WebSocket); beyond: 503
  int threads = 2;                    // --threads: network threads
  std::size_t body_limit = 1 << 20;   // --body-limit: bytes of a request body; beyond: 413
  std::size_t header_limit = 8 << 10; // --header-limit: bytes of a request's headers; beyond: 431
  std::size_t ws_message_limit = 64 << 10;  // --ws-message-limit: bytes of one incoming WebSocket message
  double read_timeout_s = 10.0;       // --read-timeout: a request must arrive whole within this
  double idle_timeout_s = 60.0;       // --idle-timeout: an idle keep-alive or WebSocket connection is closed
  double ws_send_timeout_s = 20.0;    // --ws-send-timeout: a WebSocket write stuck this long drops the client
  double rate_limit = 50.0;           // --rate-limit: requests per second per client IP (token bucket); 0 = off
  double rate_burst = 100.0;          // --rate-burst: bucket size
  double max_state_hz = 30.0;         // --max-state-hz: states per second per WebSocket client
  std::string default_images = "left";  // --images: subscription of a new WebSocket client: none, left, both
  int jpeg_quality = 80;              // --jpeg-quality: 1..100
  std::string walker = "guidance";    // --walker: guidance (the guidance cycle) or nominal (blind baseline)
  std::string token;                  // resolved from token_file or WALKGUIDE_TOKEN; never logged

  // Empty when valid, else what is wrong (names the flag).
  std::string Validate() const;
};

// Whether `address` is a loopback address (127.0.0.0/8, ::1, "localhost").
bool IsLoopback(const std::string& address);

struct ParsedArgs {
  ServerOptions options;
  bool help = false;
  std::string error;  // non-empty: exit 2 with this message
};

// Parses argv, reads --config and the token (file, else `env_token` when non-null). Never throws.
ParsedArgs ParseArgs(const std::vector<std::string>& args, const char* env_token);
std::string Usage();

}  // namespace server
