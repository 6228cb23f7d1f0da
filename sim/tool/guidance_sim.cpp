// guidance-sim: the headless runner (CONTRACT.md section 3).
#include "sim/files/files.h"
#include "sim/runner.h"
#include "sim/tool/verbs.h"

#include <opencv2/core.hpp>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

int Usage(const char* why) {
  if (why) std::fprintf(stderr, "guidance-sim: %s\n", why);
  std::fprintf(stderr,
               "usage:\n"
               "  guidance-sim run SCENARIO.json [--seed N] [--out RESULT.json] [--max-steps N] [--quiet] [--walker guidance|nominal]\n"
               "                   [--trace TRACE.jsonl]\n"
               "  guidance-sim batch SCENARIO.json... [--seeds A..B] [--jobs N] [--shard I/N] [--out RESULTS.jsonl] [--walker ...]\n"
               "  guidance-sim render SCENARIO.json [--step K] [--seed N] [--out DIR]\n"
               "  guidance-sim analyze --camera CAMERA.json --left L.png [--right R.png] [--robot MODEL] [--out OBJECTS.json] [--debug DIR]\n"
               "  guidance-sim generate --count N [--seed S] [--robot MODEL] --out DIR\n"
               "  guidance-sim figures RESULTS.jsonl... [--out DIR]\n"
               "  guidance-sim validate FILE.json...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  // One run is one thread (batch runs several with --jobs); OpenCV's own pool would oversubscribe.
  cv::setNumThreads(1);
  if (argc < 2) return Usage(nullptr);
  const std::string verb = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  if (verb == "--help" || verb == "-h" || verb == "help") return Usage(nullptr), 0;
  if (verb == "run") return sim::tool::Run(args);
  if (verb == "batch") return sim::tool::Batch(args);
  if (verb == "render") return sim::tool::Render(args);
  if (verb == "analyze") return sim::tool::Analyze(args);
  if (verb == "generate") return sim::tool::Generate(args);
  if (verb == "figures") return sim::tool::Figures(args);
  if (verb == "validate") return sim::tool::Validate(args);
  return Usage(("unknown verb '" + verb + "'").c_str());
}
