// Who may change a server's state. CHECKPOINT and SHUTDOWN stop training or
// write files, so a server obeys them only from the cluster's own control
// client, which proves itself with the run's token
// (endpoints.control_token_file). Read-only commands (STATS) stay open.
#ifndef XGDRL_TRANSPORT_CONTROL_AUTH_H_
#define XGDRL_TRANSPORT_CONTROL_AUTH_H_

#include <string>

#include "common/status.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::transport {

inline constexpr size_t kMaxControlTokenBytes = 256;

// The token in endpoints.control_token_file, without surrounding
// whitespace; "" when the field is empty (control commands are then refused).
// Errors: the file is missing, not a regular file, too long or blank.
StatusOr<std::string> LoadControlToken(const proto::Endpoints& endpoints);

// OK for STATS, and for other commands when `token` is non-empty and equals
// control.token() (compared in constant time). Otherwise PERMISSION_DENIED.
Status AuthorizeControl(const proto::Control& control,
                        const std::string& token);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_CONTROL_AUTH_H_
