// DDS Security for a deployment: the files of each identity, and their creation.
//
// A credentials folder holds, for a deployment:
//   ca.cert.pem, ca.key.pem               the certificate authority (identity and permissions)
//   governance.xml, governance.p7s        the domain's rules, signed by the CA: no
//                                         unauthenticated participant, discovery, liveliness
//                                         and every topic's data encrypted, access controlled
//   ID.cert.pem, ID.key.pem               one identity per process of the deployment and one,
//   ID.permissions.xml, ID.permissions.p7s  "tools", for the foothold commands; each may
//                                         publish and subscribe every topic of the domain
// Fast DDS's builtin plugins use them: PKI-DH authentication, Access-Permissions access
// control, AES-GCM-GMAC encryption. `foothold security init` makes them with openssl (a CA
// of its own: for tests and for a lab; a robot fleet signs with its own CA instead).
#pragma once

#include <string>
#include <vector>

#include "foothold/runtime/deployment.hpp"

namespace foothold::runtime {

/// The files one participant needs (absolute paths).
struct SecurityIdentity {
  std::string name;
  std::string ca_certificate, certificate, private_key, governance, permissions;
};

/// Identity `name` in `dir`; throws std::runtime_error naming the first missing file.
SecurityIdentity security_identity(const std::string& dir, const std::string& name);

/// The identities a deployment needs: one per process, and "tools".
std::vector<std::string> security_identities(const Deployment& deployment);

/// True when `dir` holds the files of every identity of `deployment`.
bool has_security_credentials(const Deployment& deployment, const std::string& dir);

/// Creates (or replaces) the CA, the identities and the signed documents of `deployment` in
/// `dir` with openssl; throws std::runtime_error with openssl's output when a step fails.
void create_security_credentials(const Deployment& deployment, const std::string& dir);

/// The deployment's credentials folder, resolved against its root ("" when security is off).
std::string security_directory(const Deployment& deployment);

/// `<security create="true">` and the credentials missing: creates them and returns true.
bool create_missing_security_credentials(const Deployment& deployment);

}  // namespace foothold::runtime
