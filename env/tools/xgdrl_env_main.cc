// xgdrl-env: CarRacing rollouts and benchmarks (see env/tools/env_cli.h).
#include <iostream>

#include "env/tools/env_cli.h"

int main(int argc, char** argv) {
  return xgdrl::env::EnvCliMain(argc, argv, std::cout, std::cerr);
}
