#include "common/tool_main.h"

#include <iostream>

namespace xgdrl {

int RunToolMain(const char* tool, const std::function<Status()>& body) {
  const Status status = body();
  if (status.ok()) return 0;
  std::cerr << tool << ": " << status << std::endl;
  return status.code() == StatusCode::kInvalidArgument ? 2 : 1;
}

}  // namespace xgdrl
