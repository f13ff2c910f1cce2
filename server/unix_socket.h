// The socket file `trowel serve` listens on: whether another server is alive on it, and cleaning
// up one left behind by a server that died.
//
// A Unix-domain socket file outlives its server if the server is killed, and gRPC unlinks
// whatever is at the path before it binds, so without a check a second server would silently
// take over a live one's path. A file is judged by connecting to it: a connection means a live
// server (refuse to start); ECONNREFUSED means nobody listens (a stale file, safe to remove).
#pragma once

#include <string>
#include <utility>

namespace trowel::server {

enum class SocketState {
  kAbsent,      // nothing at the path
  kStale,       // a socket file nobody listens on
  kLive,        // a socket a process accepts connections on
  kNotASocket,  // a regular file, directory, ...
  kUnknown,     // could not tell (permissions...); `detail` says why
};

// What is at `path` now; `detail` gets the reason for kUnknown.
SocketState ProbeUnixSocket(const std::string& path, std::string* detail);

// Gets `path` ready to listen on: removes a stale socket file (sets *removed_stale), and throws
// cli::CommandError, naming the path, if a live server answers on it, if something other than a
// socket is there, if the path is too long for a Unix socket address, if its directory is
// missing or not writable, or if it cannot tell.
void PrepareSocketPath(const std::string& path, bool* removed_stale);

// Identity of the file at `path` (device, inode), {0, 0} when absent: the socket is removed on
// exit only if it is still the one this server created.
std::pair<unsigned long long, unsigned long long> FileIdentity(const std::string& path);

}  // namespace trowel::server
