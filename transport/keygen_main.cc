// xgdrl-keygen: CURVE key pairs for a cluster's sockets (transport/curve.h).
//
//   xgdrl-keygen --dir DIR NAME...   DIR/NAME.key and DIR/NAME.key_secret each
//   xgdrl-keygen --cluster DIR       a server pair, a client pair, the client's
//                                    public key in DIR/authorized/, and the
//                                    --set overrides that use them (printed)
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "common/flags.h"
#include "common/tool_main.h"
#include "transport/curve.h"

namespace xgdrl::transport {
namespace {

Status MakeDirectory(const std::string& dir, mode_t mode) {
  if (::mkdir(dir.c_str(), mode) == 0 || errno == EEXIST) return Status::Ok();
  return InternalError("cannot create " + dir + ": " + std::strerror(errno));
}

Status WritePair(const std::string& dir, const std::string& name) {
  XG_ASSIGN_OR_RETURN(CurveKeyPair pair, GenerateCurveKeyPair());
  return WriteCurveKeyFiles(dir, name, pair);
}

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-keygen",
                "CURVE key pairs (Z85) for the cluster's sockets.\n"
                "  xgdrl-keygen --dir DIR NAME...  writes DIR/NAME.key "
                "(public) and DIR/NAME.key_secret (0600)\n"
                "  xgdrl-keygen --cluster DIR      a server and a client pair, "
                "DIR/authorized/client.key, and prints the --set overrides");
  std::string dir, cluster;
  flags.AddString("dir", &dir, "where NAME.key and NAME.key_secret go");
  flags.AddString("cluster", &cluster,
                  "write a whole cluster's keys into this directory");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  const std::vector<std::string>& names = flags.positional();
  if (!cluster.empty()) {
    if (!dir.empty() || !names.empty()) {
      return InvalidArgumentError("--cluster DIR takes no --dir and no names");
    }
    const std::string authorized = cluster + "/authorized";
    XG_RETURN_IF_ERROR(MakeDirectory(cluster, 0700));
    XG_RETURN_IF_ERROR(MakeDirectory(authorized, 0700));
    XG_RETURN_IF_ERROR(WritePair(cluster, "server"));
    XG_ASSIGN_OR_RETURN(CurveKeyPair client, GenerateCurveKeyPair());
    XG_RETURN_IF_ERROR(WriteCurveKeyFiles(cluster, "client", client));
    XG_RETURN_IF_ERROR(
        WriteCurvePublicKeyFile(authorized, "client", client.public_key));
    std::cout << "endpoints.curve.server_key_file=" << cluster
              << "/server.key_secret\n"
              << "endpoints.curve.server_public_key_file=" << cluster
              << "/server.key\n"
              << "endpoints.curve.client_key_file=" << cluster
              << "/client.key_secret\n"
              << "endpoints.curve.authorized_clients_dir=" << authorized
              << "\n";
    return Status::Ok();
  }
  if (dir.empty() || names.empty()) {
    return InvalidArgumentError(
        "give --dir DIR NAME... or --cluster DIR (see --help)");
  }
  for (const std::string& name : names) {
    XG_RETURN_IF_ERROR(WritePair(dir, name));
    std::cout << dir << "/" << name << ".key\n";
  }
  return Status::Ok();
}

}  // namespace
}  // namespace xgdrl::transport

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-keygen",
                            [&] { return xgdrl::transport::Main(argc, argv); });
}
