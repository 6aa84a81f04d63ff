// xgdrl-ensemble-checkpoints: writes a Q ensemble of learner checkpoints of
// one run (eval/checkpoint_ensemble.h). Exit 0 on success, 1 on an error, 2
// on bad usage.
#include <iostream>
#include <string>

#include "common/flags.h"
#include "common/tool_main.h"
#include "eval/checkpoint_ensemble.h"

namespace {

using xgdrl::Status;

Status Main(int argc, char** argv) {
  xgdrl::FlagSet flags(
      "xgdrl-ensemble-checkpoints",
      "Writes --out: the first learner checkpoint given, with the online "
      "Q-networks of the others (the same architecture) as its Q ensemble. "
      "Its policy (xgdrl-eval, the actors) acts on the mean of their "
      "Q-values. Usage: xgdrl-ensemble-checkpoints --out FILE CKPT...");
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
      xgdrl::eval::WriteEnsembleCheckpoint(flags.positional(), out));
  std::cout << "written " << out << ": a Q ensemble of "
            << flags.positional().size() << " checkpoints\n";
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-ensemble-checkpoints",
                            [&] { return Main(argc, argv); });
}
