#pragma once
// The verbs of guidance-sim. Each takes the arguments after the verb and returns the exit status:
// 0 success, 1 a run failed (or did not end as its scenario expects), 2 bad arguments or files.
#include <string>
#include <vector>

namespace sim::tool {

int Run(const std::vector<std::string>& args);
int Batch(const std::vector<std::string>& args);
int Render(const std::vector<std::string>& args);
int Analyze(const std::vector<std::string>& args);
int Generate(const std::vector<std::string>& args);
int Figures(const std::vector<std::string>& args);
int Validate(const std::vector<std::string>& args);

// Prints "guidance-sim: msg" to stderr and returns 2.
int Fail(const std::string& msg);

}  // namespace sim::tool
