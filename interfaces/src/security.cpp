#include "foothold/runtime/security.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace foothold::runtime {
namespace {

bool exists(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0;
}

std::string join(const std::string& dir, const std::string& file) { return dir + "/" + file; }

std::string absolute(const std::string& path) {
  if (!path.empty() && path[0] == '/') return path;
  std::array<char, 4096> cwd{};
  if (!getcwd(cwd.data(), cwd.size())) return path;
  return std::string(cwd.data()) + "/" + path;
}

std::string subject(const std::string& identity) { return "CN=foothold-" + identity; }

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

/// Runs an openssl command line (arguments quoted by the caller); its output is kept for the
/// error message.
void openssl(const std::string& arguments) {
  const std::string command = "openssl " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("security: cannot run openssl (is it installed?)");
  std::string output;
  std::array<char, 512> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe)) output += buffer.data();
  const int status = pclose(pipe);
  if (status != 0)
    throw std::runtime_error("security: 'openssl " + arguments + "' failed" +
                             (WIFEXITED(status) && WEXITSTATUS(status) == 127
                                  ? " (openssl not found: apt-get install openssl)"
                                  : "") +
                             ":\n" + output);
}

std::string quoted(const std::string& path) { return "'" + path + "'"; }

std::string governance_xml(int domain) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- foothold: who may join domain )" + std::to_string(domain) + R"( and how it is protected. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id>)" + std::to_string(domain) + R"(</id></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string permissions_xml(const std::string& identity, int domain) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="foothold_)" + identity + R"(">
      <subject_name>)" + subject(identity) + R"(</subject_name>
      <validity>
        <not_before>2020-01-01T00:00:00</not_before>
        <not_after>2045-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains><id>)" + std::to_string(domain) + R"(</id></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

}  // namespace

SecurityIdentity security_identity(const std::string& dir, const std::string& name) {
  const std::string root = absolute(dir);
  SecurityIdentity id{name,
                      join(root, "ca.cert.pem"),
                      join(root, name + ".cert.pem"),
                      join(root, name + ".key.pem"),
                      join(root, "governance.p7s"),
                      join(root, name + ".permissions.p7s")};
  for (const std::string* file : {&id.ca_certificate, &id.certificate, &id.private_key,
                                  &id.governance, &id.permissions})
    if (!exists(*file))
      throw std::runtime_error("security: " + *file + " is missing (identity '" + name +
                               "'; create the credentials with: foothold security init "
                               "DEPLOYMENT.xml " + dir + ")");
  return id;
}

std::vector<std::string> security_identities(const Deployment& deployment) {
  std::vector<std::string> names;
  for (const auto& process : deployment.processes) names.push_back(process.name);
  names.push_back("tools");
  return names;
}

bool has_security_credentials(const Deployment& deployment, const std::string& dir) {
  try {
    for (const auto& name : security_identities(deployment)) security_identity(dir, name);
  } catch (const std::runtime_error&) {
    return false;
  }
  return true;
}

std::string security_directory(const Deployment& deployment) {
  const std::string& dir = deployment.security.dir;
  if (dir.empty() || dir[0] == '/') return dir;
  return deployment.root_directory.empty() ? dir : deployment.root_directory + "/" + dir;
}

void create_security_credentials(const Deployment& deployment, const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw std::runtime_error("security: cannot create " + dir + ": " + error.message());
  const std::string ca_key = join(dir, "ca.key.pem"), ca_cert = join(dir, "ca.cert.pem");
  // ECDSA P-256 keys and certificates: what Fast DDS's PKI-DH plugin accepts.
  openssl("ecparam -name prime256v1 -genkey -noout -out " + quoted(ca_key));
  openssl("req -new -x509 -sha256 -days 3650 -key " + quoted(ca_key) + " -out " + quoted(ca_cert) +
          " -subj '/CN=foothold " + deployment.name + " CA'");
  write_file(join(dir, "governance.xml"), governance_xml(deployment.domain));
  openssl("smime -sign -in " + quoted(join(dir, "governance.xml")) + " -text -out " +
          quoted(join(dir, "governance.p7s")) + " -signer " + quoted(ca_cert) + " -inkey " +
          quoted(ca_key));
  for (const auto& name : security_identities(deployment)) {
    const std::string key = join(dir, name + ".key.pem"), cert = join(dir, name + ".cert.pem");
    const std::string request = join(dir, name + ".csr.pem");
    openssl("ecparam -name prime256v1 -genkey -noout -out " + quoted(key));
    openssl("req -new -sha256 -key " + quoted(key) + " -out " + quoted(request) + " -subj '/" +
            subject(name) + "'");
    openssl("x509 -req -sha256 -days 3650 -in " + quoted(request) + " -CA " + quoted(ca_cert) +
            " -CAkey " + quoted(ca_key) + " -CAcreateserial -out " + quoted(cert));
    std::remove(request.c_str());
    const std::string permissions = join(dir, name + ".permissions.xml");
    write_file(permissions, permissions_xml(name, deployment.domain));
    openssl("smime -sign -in " + quoted(permissions) + " -text -out " +
            quoted(join(dir, name + ".permissions.p7s")) + " -signer " + quoted(ca_cert) +
            " -inkey " + quoted(ca_key));
  }
  std::remove(join(dir, "ca.cert.srl").c_str());
}

}  // namespace foothold::runtime

namespace foothold::runtime {

bool create_missing_security_credentials(const Deployment& deployment) {
  if (deployment.security.dir.empty() || !deployment.security.create_missing) return false;
  const std::string dir = security_directory(deployment);
  if (has_security_credentials(deployment, dir)) return false;
  create_security_credentials(deployment, dir);
  return true;
}

}  // namespace foothold::runtime
