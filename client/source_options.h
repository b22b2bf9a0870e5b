// What the client commands share on their command lines: CURVE key files, the default database,
// and where status and results come from.
#ifndef MCSWEEP_CLIENT_SOURCE_OPTIONS_H_
#define MCSWEEP_CLIENT_SOURCE_OPTIONS_H_

#include <string>

#include "common/status.h"
#include "common/transport.h"

namespace mcsweep {

// CURVE key files on the command line of a worker or client.
struct ClientKeyOptions {
  std::string server_key;  // the coordinator's .pub
  std::string key;         // our .key
};
// The ClientSecurity those files give (disabled when none is named); InvalidArgument naming the
// option when one is missing or unreadable.
StatusOr<ClientSecurity> LoadClientSecurity(const ClientKeyOptions& options);

// The database `mcsweep run` and `mcsweep coordinator` write when not told otherwise, and the
// query commands read when given neither --coordinator nor --db.
inline constexpr const char* kDefaultDatabase = "mcsweep.db";

// Where status and results come from: a running coordinator or a database file.
struct SourceOptions {
  std::string coordinator;  // endpoint
  std::string db;           // path
  int timeout_ms = 5000;
  ClientKeyOptions keys;
};

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_SOURCE_OPTIONS_H_
