// xgdrl-explain: asks xgdrl-explainer why / why not, for ground truth and
// for the resource ledger (explainer/explain_cli.h has the commands).
#include <iostream>

#include "explainer/explain_cli.h"

int main(int argc, char** argv) {
  return xgdrl::explainer::RunExplainCli(
      std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
