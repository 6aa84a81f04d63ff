// xgdrl-average-checkpoints: writes the average of learner checkpoints of
// one run (eval/checkpoint_average.h). Exit 0 on success, 1 on an error, 2
// on bad usage.
#include <iostream>
#include <string>

#include "common/flags.h"
#include "common/tool_main.h"
#include "eval/checkpoint_average.h"

namespace {

using xgdrl::Status;

Status Main(int argc, char** argv) {
  xgdrl::FlagSet flags(
      "xgdrl-average-checkpoints",
      "Averages the online networks' parameters of the learner checkpoints "
      "given as arguments (the same architecture; for example consecutive "
      "checkpoints of one run) and writes --out, a checkpoint that holds the "
      "means and otherwise the last file's state (Adam, targets, header). "
      "Usage: xgdrl-average-checkpoints --out FILE CKPT...");
  std::string out;
  flags.AddString("out", &out, "checkpoint to write; required");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  if (out.empty() || flags.positional().empty()) {
    return xgdrl::InvalidArgumentError(
        "--out FILE and at least one checkpoint are required (see --help)");
  }
  XG_RETURN_IF_ERROR(
      xgdrl::eval::WriteAveragedCheckpoint(flags.positional(), out));
  std::cout << "written " << out << ": the average of "
            << flags.positional().size() << " checkpoints\n";
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-average-checkpoints",
                            [&] { return Main(argc, argv); });
}
