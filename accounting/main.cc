// xgdrl-accounting: the transition accounting of a stopped run
// (accounting/accounting.h). Prints it, writes RUN_DIR/accounting.json and,
// with --check, exits 1 when it does not balance.
#include <iostream>

#include "accounting/accounting.h"
#include "common/atomic_file.h"
#include "common/flags.h"
#include "common/tool_main.h"

namespace xgdrl::accounting {
namespace {

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-accounting",
                "Accounts for every transition of a run: produced = stored "
                "+ lost (with where), from RUN_DIR/accounting/ (the actors' "
                "counter files and the replay's final stats).");
  std::string run_dir, out;
  bool check = false;
  flags.AddString("run-dir", &run_dir, "the run directory (required)");
  flags.AddString("out", &out,
                  "JSON output (default: RUN_DIR/accounting.json)");
  flags.AddBool("check", &check, "exit 1 if the accounting does not balance");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  if (run_dir.empty()) return InvalidArgumentError("--run-dir is required");
  if (out.empty()) out = run_dir + "/accounting.json";
  XG_ASSIGN_OR_RETURN(const proto::RunAccounting account,
                      AccountRunDir(run_dir));
  XG_RETURN_IF_ERROR(WriteFileAtomically(out, ToJson(account)));
  std::cout << Describe(account) << std::endl;
  if (check && !account.balanced()) {
    return FailedPreconditionError("the accounting does not balance (" + out +
                                   ")");
  }
  return Status::Ok();
}

}  // namespace
}  // namespace xgdrl::accounting

int main(int argc, char** argv) {
  return xgdrl::RunToolMain(
      "xgdrl-accounting", [&] { return xgdrl::accounting::Main(argc, argv); });
}
