// xgdrl-explain: the command-line client of xgdrl-explainer.
//
//   xgdrl-explain why --actor 2 [--action A] [--card card.png]
//   xgdrl-explain why --frames a.png b.png c.png [--running-return R]
//   xgdrl-explain why --track-seed S --actions 4,4,1,... [--config ...]
//   xgdrl-explain why-not --actor 2 --action 5
//   xgdrl-explain ground-truth --actor 2 --rollouts 64 [--seed S]
//   xgdrl-explain resources [--history] [--rows N]
//   xgdrl-explain status
// Common: --endpoint (default: endpoints.explainer of --config, else
// tcp://127.0.0.1:5553), --timeout ms, --json.
//
// Exit codes: 0 answered; 1 usage error or an error reply; 2 the service
// did not answer (down or unreachable), with a message saying so.
#ifndef XGDRL_EXPLAINER_EXPLAIN_CLI_H_
#define XGDRL_EXPLAINER_EXPLAIN_CLI_H_

#include <ostream>
#include <string>
#include <vector>

namespace xgdrl::explainer {

// args without the program name. Writes answers to out, errors to err.
int RunExplainCli(const std::vector<std::string>& args, std::ostream& out,
                  std::ostream& err);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EXPLAIN_CLI_H_
