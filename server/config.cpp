#include "server/config.h"

#include <nlohmann/json.hpp>

#include <arpa/inet.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

enum class Kind { kString, kPath, kInt, kSize, kDouble, kList };

struct Setting {
  const char* flag;  // without the leading "--"
  const char* key;   // in the --config file
  Kind kind;
  std::function<void(ServerOptions&, const json&)> set;
  const char* help;
};

template <class T>
std::function<void(ServerOptions&, const json&)> Field(T ServerOptions::*member) {
  return [member](ServerOptions& o, const json& v) { o.*member = v.get<T>(); };
}

const std::vector<Setting>& Settings() {
  static const std::vector<Setting> s = {
      {"scenario", "scenario", Kind::kPath, Field(&ServerOptions::scenario_file), "walk-scenario/1 file to run"},
      {"bind", "bind", Kind::kString, Field(&ServerOptions::bind), "address to listen on (default 127.0.0.1)"},
      {"port", "port", Kind::kInt, Field(&ServerOptions::port), "TCP port (default 8080; 0 = any free port)"},
      {"web-root", "web_root", Kind::kPath, Field(&ServerOptions::web_root), "directory of the dashboard"},
      {"token-file", "token_file", Kind::kPath, Field(&ServerOptions::token_file), "file holding the API token"},
      {"speed", "speed", Kind::kDouble, Field(&ServerOptions::speed), "sim time per wall time (0 = fastest)"},
      {"allow-origin", "allow_origins", Kind::kList,
       [](ServerOptions& o, const json& v) {
         for (const auto& e : v) o.allow_origins.push_back(e.get<std::string>());
       },
       "extra allowed Origin, e.g. http://host:5173 (repeatable)"},
      {"max-clients", "max_clients", Kind::kInt, Field(&ServerOptions::max_clients), "open connections (503 beyond)"},
      {"threads", "threads", Kind::kInt, Field(&ServerOptions::threads), "network threads"},
      {"body-limit", "body_limit", Kind::kSize, Field(&ServerOptions::body_limit), "request body bytes (413 beyond)"},
      {"header-limit", "header_limit", Kind::kSize, Field(&ServerOptions::header_limit), "request header bytes"},
      {"ws-message-limit", "ws_message_limit", Kind::kSize, Field(&ServerOptions::ws_message_limit),
       "incoming WebSocket message bytes"},
      {"read-timeout", "read_timeout_s", Kind::kDouble, Field(&ServerOptions::read_timeout_s), "s to read a request"},
      {"idle-timeout", "idle_timeout_s", Kind::kDouble, Field(&ServerOptions::idle_timeout_s), "s idle before close"},
      {"ws-send-timeout", "ws_send_timeout_s", Kind::kDouble, Field(&ServerOptions::ws_send_timeout_s),
       "s a WebSocket write may stall before the client is dropped"},
      {"rate-limit", "rate_limit", Kind::kDouble, Field(&ServerOptions::rate_limit),
       "requests/s per client IP (0 = off)"},
      {"rate-burst", "rate_burst", Kind::kDouble, Field(&ServerOptions::rate_burst), "token bucket size"},
      {"max-state-hz", "max_state_hz", Kind::kDouble, Field(&ServerOptions::max_state_hz),
       "states/s per WebSocket client"},
      {"images", "images", Kind::kString, Field(&ServerOptions::default_images),
       "initial image subscription: none, left, both"},
      {"jpeg-quality", "jpeg_quality", Kind::kInt, Field(&ServerOptions::jpeg_quality), "1..100"},
      {"walker", "walker", Kind::kString, Field(&ServerOptions::walker), "guidance or nominal"},
  };
  return s;
}

// Converts a flag's text to the JSON value of its kind; throws std::invalid_argument with the reason.
json FlagValue(Kind kind, const std::string& text) {
  switch (kind) {
    case Kind::kString:
    case Kind::kPath: return text;
    case Kind::kList: return json::array({text});
    case Kind::kInt:
    case Kind::kSize: {
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno == ERANGE) throw std::invalid_argument("expected an integer");
      if (kind == Kind::kSize && v < 0) throw std::invalid_argument("must be >= 0");
      if (v > (1LL << 40) || v < -(1LL << 40)) throw std::invalid_argument("out of range");
      return v;
    }
    case Kind::kDouble: {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(v)) throw std::invalid_argument("expected a number");
      return v;
    }
  }
  return nullptr;
}

// Checks a config-file value's type; returns what is wrong or "".
std::string CheckType(Kind kind, const json& v) {
  switch (kind) {
    case Kind::kString:
    case Kind::kPath: return v.is_string() ? "" : "expected a string";
    case Kind::kInt: return v.is_number_integer() ? "" : "expected an integer";
    case Kind::kSize: return v.is_number_unsigned() ? "" : "expected a non-negative integer";
    case Kind::kDouble: return v.is_number() && std::isfinite(v.get<double>()) ? "" : "expected a number";
    case Kind::kList:
      if (!v.is_array()) return "expected an array of strings";
      for (const auto& e : v)
        if (!e.is_string()) return "expected an array of strings";
      return "";
  }
  return "unknown";
}

std::string ReadToken(const std::string& path, std::string& token) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "--token-file " + path + ": cannot be read";
  std::getline(in, token);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ' || token.back() == '\t')) token.pop_back();
  if (token.empty()) return "--token-file " + path + ": the first line is empty";
  return "";
}

}  // namespace

bool IsLoopback(const std::string& address) {
  if (address == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, address.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
  return false;
}

std::string ServerOptions::Validate() const {
  in_addr v4{};
  in6_addr v6{};
  if (inet_pton(AF_INET, bind.c_str(), &v4) != 1 && inet_pton(AF_INET6, bind.c_str(), &v6) != 1)
    return "--bind " + bind + ": not an IPv4 or IPv6 address";
  if (port < 0 || port > 65535) return "--port: must be in 0..65535";
  if (!(speed >= 0.0 && speed <= 1000.0)) return "--speed: must be in [0, 1000]";
  if (max_clients < 1 || max_clients > 100000) return "--max-clients: must be in 1..100000";
  if (threads < 1 || threads > 64) return "--threads: must be in 1..64";
  if (body_limit < 1024) return "--body-limit: must be >= 1024";
  if (header_limit < 1024) return "--header-limit: must be >= 1024";
  if (ws_message_limit < 256) return "--ws-message-limit: must be >= 256";
  if (!(read_timeout_s > 0.0)) return "--read-timeout: must be > 0";
  if (!(idle_timeout_s > 0.0)) return "--idle-timeout: must be > 0";
  if (!(ws_send_timeout_s > 0.0)) return "--ws-send-timeout: must be > 0";
  if (!(rate_limit >= 0.0)) return "--rate-limit: must be >= 0";
  if (rate_limit > 0.0 && !(rate_burst >= 1.0)) return "--rate-burst: must be >= 1";
  if (!(max_state_hz > 0.0 && max_state_hz <= 1000.0)) return "--max-state-hz: must be in (0, 1000]";
  if (default_images != "none" && default_images != "left" && default_images != "both")
    return "--images: must be none, left or both";
  if (jpeg_quality < 1 || jpeg_quality > 100) return "--jpeg-quality: must be in 1..100";
  if (walker != "guidance" && walker != "nominal") return "--walker: must be guidance or nominal";
  for (const auto& o : allow_origins)
    if (o.rfind("http://", 0) != 0 && o.rfind("https://", 0) != 0)
      return "--allow-origin " + o + ": must start with http:// or https://";
  if (!web_root.empty() && !std::filesystem::is_directory(web_root))
    return "--web-root " + web_root + ": not a directory";
  if (!IsLoopback(bind) && token.empty())
    return "refusing to bind to non-loopback address " + bind +
           " without a token: give --token-file FILE or set WALKGUIDE_TOKEN";
  return "";
}

std::string Usage() {
  std::ostringstream out;
  out << "usage: guidanced [--scenario FILE] [--bind 127.0.0.1] [--port 8080] [--web-root DIR]\n"
         "                 [--token-file FILE] [--speed 1.0] [--config FILE] [options]\n\n";
  out << "  --config FILE          JSON object with any of the keys below (flags override it)\n";
  for (const auto& s : Settings()) {
    std::string left = std::string("--") + s.flag + " (" + s.key + ")";
    if (left.size() < 38) left.resize(38, ' ');
    out << "  " << left << " " << s.help << "\n";
  }
  out << "\nThe token is read from --token-file, else from the environment variable WALKGUIDE_TOKEN.\n";
  return out.str();
}

ParsedArgs ParseArgs(const std::vector<std::string>& args, const char* env_token) {
  ParsedArgs r;
  ServerOptions& o = r.options;
  const auto find = [](const std::string& flag) -> const Setting* {
    for (const auto& s : Settings())
      if (flag == s.flag) return &s;
    return nullptr;
  };
  // Split "--flag=value" and "--flag value" into pairs first; --config is applied before the others.
  std::vector<std::pair<std::string, std::string>> flags;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "-h" || a == "--help") {
      r.help = true;
      return r;
    }
    if (a.rfind("--", 0) != 0) {
      r.error = "unexpected argument '" + a + "'";
      return r;
    }
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else {
      if (i + 1 >= args.size()) {
        r.error = "--" + name + ": missing value";
        return r;
      }
      value = args[++i];
    }
    if (name != "config" && !find(name)) {
      r.error = "unknown flag --" + name;
      return r;
    }
    flags.emplace_back(name, value);
  }
  for (const auto& [name, value] : flags) {
    if (name != "config") continue;
    o.config_file = value;
    std::ifstream in(value);
    if (!in) {
      r.error = "--config " + value + ": cannot be read";
      return r;
    }
    json j;
    try {
      j = json::parse(in);
    } catch (const json::parse_error& e) {
      r.error = "--config " + value + ": invalid JSON: " + e.what();
      return r;
    }
    if (!j.is_object()) {
      r.error = "--config " + value + ": expected a JSON object";
      return r;
    }
    const fs::path base = fs::path(value).parent_path();
    for (const auto& [key, v] : j.items()) {
      const Setting* s = nullptr;
      for (const auto& c : Settings())
        if (key == c.key) s = &c;
      if (!s) {
        r.error = "--config " + value + ": " + key + ": unknown key";
        return r;
      }
      if (const std::string bad = CheckType(s->kind, v); !bad.empty()) {
        r.error = "--config " + value + ": " + key + ": " + bad;
        return r;
      }
      json vv = v;
      if (s->kind == Kind::kPath && fs::path(v.get<std::string>()).is_relative())
        vv = (base / v.get<std::string>()).string();  // relative to the config file
      s->set(o, vv);
    }
  }
  for (const auto& [name, value] : flags) {
    if (name == "config") continue;
    const Setting* s = find(name);
    try {
      s->set(o, FlagValue(s->kind, value));
    } catch (const std::exception& e) {
      r.error = "--" + name + " " + value + ": " + e.what();
      return r;
    }
  }
  if (!o.token_file.empty()) {
    r.error = ReadToken(o.token_file, o.token);
    if (!r.error.empty()) return r;
  } else if (env_token && *env_token) {
    o.token = env_token;
  }
  r.error = o.Validate();
  return r;
}

}  // namespace server
