#include "transport/shutdown.h"

#include <atomic>
#include <csignal>

namespace xgdrl::transport {
namespace {

// -1: not requested; 0: requested by the program; >0: the signal number.
std::atomic<int> g_shutdown{-1};
static_assert(std::atomic<int>::is_always_lock_free,
              "the signal handler needs a lock-free atomic");

extern "C" void OnShutdownSignal(int signo) {
  int expected = -1;
  g_shutdown.compare_exchange_strong(expected, signo);
}

}  // namespace

void InstallShutdownHandlers() {
  struct sigaction action = {};
  action.sa_handler = OnShutdownSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: interrupt blocking polls
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool ShutdownRequested() { return g_shutdown.load() >= 0; }

int ShutdownSignal() {
  int v = g_shutdown.load();
  return v > 0 ? v : 0;
}

void RequestShutdown() {
  int expected = -1;
  g_shutdown.compare_exchange_strong(expected, 0);
}

}  // namespace xgdrl::transport
