// RunToolMain: the shared tail of every xgdrl binary's main().
//
//   int main(int argc, char** argv) {
//     return xgdrl::RunToolMain("xgdrl-replay",
//                               [&] { return xgdrl::replay::Main(argc, argv);
//                               });
//   }
//
// Runs body. On a non-OK Status prints "<tool>: <status>" to stderr and
// returns 2 for INVALID_ARGUMENT (a usage error: unknown flag, bad value) and
// 1 for anything else; returns 0 on OK.
#ifndef XGDRL_COMMON_TOOL_MAIN_H_
#define XGDRL_COMMON_TOOL_MAIN_H_

#include <functional>

#include "common/status.h"

namespace xgdrl {

int RunToolMain(const char* tool, const std::function<Status()>& body);

}  // namespace xgdrl

#endif  // XGDRL_COMMON_TOOL_MAIN_H_
