// SIGINT/SIGTERM handling for every xgdrl main.
//
//   InstallShutdownHandlers();
//   while (!ShutdownRequested()) { ... poll with a timeout ... }
//
// The handlers only set an atomic flag (async-signal-safe). They are installed
// without SA_RESTART, so a blocking zmq poll returns early (EINTR) and loops
// see the flag at once. Thread-safe; all functions may be called from any
// thread.
#ifndef XGDRL_TRANSPORT_SHUTDOWN_H_
#define XGDRL_TRANSPORT_SHUTDOWN_H_

namespace xgdrl::transport {

// Installs the SIGINT and SIGTERM handlers. Idempotent.
void InstallShutdownHandlers();

// True once SIGINT or SIGTERM arrived or RequestShutdown() was called.
bool ShutdownRequested();

// The signal number that requested shutdown; 0 if none or RequestShutdown().
int ShutdownSignal();

// Sets the flag from the program itself (e.g. a SHUTDOWN control message).
void RequestShutdown();

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_SHUTDOWN_H_
