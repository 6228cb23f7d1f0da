#pragma once
// A small strict parser for "--flag value" arguments: unknown flags and missing values are errors.
#include <charconv>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace sim::tool {

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> flags;
  std::string error;  // empty when parsed

  static Args Parse(const std::vector<std::string>& in, const std::set<std::string>& with_value,
                    const std::set<std::string>& switches) {
    Args a;
    for (size_t i = 0; i < in.size(); ++i) {
      const std::string& s = in[i];
      if (s.rfind("--", 0) != 0) {
        a.positional.push_back(s);
      } else if (switches.count(s)) {
        a.flags[s] = "1";
      } else if (with_value.count(s)) {
        if (i + 1 >= in.size()) return a.error = s + ": needs a value", a;
        a.flags[s] = in[++i];
      } else {
        return a.error = "unknown option " + s, a;
      }
    }
    return a;
  }
  bool Has(const std::string& f) const { return flags.count(f) > 0; }
  std::string Get(const std::string& f, const std::string& def = "") const {
    auto it = flags.find(f);
    return it == flags.end() ? def : it->second;
  }
};

// Parses a whole decimal integer; empty on anything else.
inline std::optional<long> ParseInt(const std::string& s) {
  long v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

}  // namespace sim::tool
