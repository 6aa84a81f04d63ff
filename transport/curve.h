// CURVE keys and the policy that goes with them (proto CurveConfig).
//
// Key files are text. NAME.key holds one line `public-key = "Z85"`;
// NAME.key_secret (mode 0600) holds that line and `secret-key = "Z85"`. A Z85
// key is 40 characters of ZeroMQ's Z85 alphabet (32 bytes). Readers accept
// '#' comment lines and refuse anything else, files over 4 KiB and non-regular
// files.
//
// Errors: NotFound (missing file or directory), InvalidArgument (malformed,
// or a pair whose secret key does not give its public key), FailedPrecondition
// (a secret file readable by group or others), Internal (libzmq without
// CURVE, write failures).
#ifndef XGDRL_TRANSPORT_CURVE_H_
#define XGDRL_TRANSPORT_CURVE_H_

#include <optional>
#include <set>
#include <string>

#include "common/status.h"
#include "proto/config.pb.h"

namespace xgdrl::transport {

struct CurveKeyPair {
  std::string public_key;  // Z85, 40 characters
  std::string secret_key;
};

// A fresh pair from libsodium's randomness (via zmq_curve_keypair).
StatusOr<CurveKeyPair> GenerateCurveKeyPair();

// Writes DIR/NAME.key and DIR/NAME.key_secret (0600). NAME is [A-Za-z0-9_-]+;
// existing files are not overwritten (FailedPrecondition).
Status WriteCurveKeyFiles(const std::string& dir, const std::string& name,
                          const CurveKeyPair& pair);

// DIR/NAME.key alone (to admit a client: a copy of its public key).
Status WriteCurvePublicKeyFile(const std::string& dir, const std::string& name,
                               const std::string& public_key);

// A NAME.key_secret file; its secret key must give its public key.
StatusOr<CurveKeyPair> ReadCurveKeyPair(const std::string& path);
// The public key of a NAME.key (or NAME.key_secret) file.
StatusOr<std::string> ReadCurvePublicKey(const std::string& path);
// The public keys of every *.key file in `dir` (other names are ignored). At
// most 4096 keys; an empty directory is an error (nobody could connect).
StatusOr<std::set<std::string>> ReadAuthorizedKeys(const std::string& dir);

// Everything a process needs to speak CURVE, from the files of a CurveConfig.
struct CurveSettings {
  CurveKeyPair server;               // a server socket's identity
  std::string server_public_key;     // what a client expects to meet
  CurveKeyPair client;               // a client socket's identity
  std::set<std::string> authorized;  // client public keys a server admits
};

// In memory, no files: a fresh server pair and one admitted client pair (for
// benchmarks and tests of a context that is both server and client).
StatusOr<CurveSettings> EphemeralCurveSettings();

// nullopt when no field of `curve` is set; an error when only some are, or
// when a file is missing or malformed.
StatusOr<std::optional<CurveSettings>> LoadCurveSettings(
    const proto::CurveConfig& curve);

// True for ipc:// and inproc:// and for tcp:// to 127.0.0.0/8, [::1] or
// localhost: addresses no other host can reach.
bool IsLoopbackEndpoint(const std::string& endpoint);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_CURVE_H_
