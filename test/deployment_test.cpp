// Malformed deployments are rejected with file:line and what was expected.
#include <gtest/gtest.h>

#include <string>

#include "foothold/runtime/deployment.hpp"
#include "foothold/runtime/executor.hpp"

using namespace foothold::runtime;

namespace {

struct BadDeployment {
  const char* what;
  std::string xml;
  int line;
  const char* message;
};

void PrintTo(const BadDeployment& bad, std::ostream* out) { *out << bad.what; }

std::string wrap(const std::string& body) {
  return "<deployment name=\"t\" period=\"0.001\">\n" + body + "\n</deployment>\n";
}

const std::string kPlant = "<process name=\"p\">\n<component name=\"plant\" plugin=\"simbody_pendulum\"/>\n</process>";

}  // namespace

class MalformedDeployment : public ::testing::TestWithParam<BadDeployment> {};

TEST_P(MalformedDeployment, IsRejectedWithFileAndLine) {
  const BadDeployment& bad = GetParam();
  try {
    parse_deployment(bad.xml, "bad.xml", "/tmp");
    FAIL() << bad.what << ": accepted";
  } catch (const DeploymentError& error) {
    EXPECT_EQ(error.file(), "bad.xml") << bad.what;
    EXPECT_EQ(error.line(), bad.line) << bad.what << ": " << error.what();
    EXPECT_NE(std::string(error.what()).find(bad.message), std::string::npos)
        << bad.what << ": " << error.what();
    EXPECT_EQ(std::string(error.what()).rfind("bad.xml:" + std::to_string(bad.line) + ": ", 0), 0u)
        << error.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, MalformedDeployment,
    ::testing::Values(
        BadDeployment{"malformed XML", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\">\n</process>"), 3, "malformed XML"},
        BadDeployment{"wrong root", "<deploy name=\"t\"/>", 1, "expected <deployment>"},
        BadDeployment{"unknown element", wrap("<proces name=\"p\"/>"), 2, "unknown element <proces>"},
        BadDeployment{"unknown attribute", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\" rate=\"2\"/>\n</process>"), 3, "unknown attribute 'rate'"},
        BadDeployment{"missing plugin", wrap("<process name=\"p\">\n<component name=\"a\"/>\n</process>"), 3, "needs attribute 'plugin'"},
        BadDeployment{"bad period", "<deployment name=\"t\" period=\"fast\">\n" + kPlant + "</deployment>", 1, "expected a positive number"},
        BadDeployment{"negative duration", "<deployment name=\"t\" duration=\"-1\">\n" + kPlant + "</deployment>", 1, "non-negative"},
        BadDeployment{"bad mode", "<deployment name=\"t\" mode=\"turbo\">\n" + kPlant + "</deployment>", 1, "expected lockstep or realtime"},
        BadDeployment{"bad transport", "<deployment name=\"t\" transport=\"wifi\">\n" + kPlant + "</deployment>", 1, "expected localhost, shm or lan"},
        BadDeployment{"bad lockstep link", "<deployment name=\"t\" lockstep_link=\"pipe\">\n" + kPlant + "</deployment>", 1, "lockstep_link 'pipe': expected shared_memory or dds"},
        BadDeployment{"negative lockstep spin", "<deployment name=\"t\" lockstep_spin=\"-0.001\">\n" + kPlant + "</deployment>", 1, "non-negative"},
        BadDeployment{"zero divisor", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\" divisor=\"0\"/>\n</process>"), 3, "expected an integer in [1"},
        BadDeployment{"period not a multiple", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\" period=\"0.0015\"/>\n</process>"), 3, "not a whole multiple"},
        BadDeployment{"duplicate component", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\"/>\n<component name=\"a\" plugin=\"y\"/>\n</process>"), 4, "defined twice"},
        BadDeployment{"duplicate process", wrap(kPlant + "\n<process name=\"p\">\n<component name=\"b\" plugin=\"x\"/>\n</process>"), 5, "process 'p' is defined twice"},
        BadDeployment{"empty process", wrap("<process name=\"p\">\n</process>"), 2, "has no <component>"},
        BadDeployment{"param without value", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\">\n<param name=\"kp\"/>\n</component>\n</process>"), 4, "needs attribute 'value'"},
        BadDeployment{"reserved topic", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\">\n<remap port=\"s\" topic=\"foothold/status\"/>\n</component>\n</process>"), 4, "reserved"},
        BadDeployment{"bad component name", wrap("<process name=\"p\">\n<component name=\"a b\" plugin=\"x\"/>\n</process>"), 3, "letters, digits"},
        BadDeployment{"security without dir", wrap("<security/>\n" + kPlant), 2, "needs attribute 'dir'"},
        BadDeployment{"security create not boolean", wrap("<security dir=\"s\" create=\"yes\"/>\n" + kPlant), 2, "expected true or false"},
        BadDeployment{"unknown arg in a value", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\">\n<param name=\"k\" value=\"$(gain)\"/>\n</component>\n</process>"), 4, "no <arg name=\"gain\">"},
        BadDeployment{"lone dollar", wrap("<process name=\"p\">\n<component name=\"a\" plugin=\"x\">\n<param name=\"k\" value=\"5$\"/>\n</component>\n</process>"), 4, "a '$' is $(ARG) or $$"},
        BadDeployment{"arg twice", wrap("<arg name=\"s\" value=\"1\"/>\n<arg name=\"s\" value=\"2\"/>\n" + kPlant), 3, "arg 's' is defined twice"},
        BadDeployment{"no process", "<deployment name=\"t\"/>", 1, "has no <process>"}),
    [](const ::testing::TestParamInfo<BadDeployment>& param_info) {
      std::string name = param_info.param.what;
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

// Errors that need the plugins' declarations: found when the executor wires the graph.
struct BadWiring {
  const char* what;
  std::string components;
  int line;
  const char* message;
};

void PrintTo(const BadWiring& bad, std::ostream* out) { *out << bad.what; }

class MiswiredDeployment : public ::testing::TestWithParam<BadWiring> {};

TEST_P(MiswiredDeployment, IsRejectedWithFileAndLine) {
  const BadWiring& bad = GetParam();
  const std::string xml = "<deployment name=\"t\" period=\"0.001\">\n<process name=\"p\">\n" +
                          bad.components + "\n</process>\n</deployment>\n";
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  try {
    Executor executor(parse_deployment(xml, "wiring.xml", "/tmp"), options);
    executor.setup();
    FAIL() << bad.what << ": accepted";
  } catch (const DeploymentError& error) {
    EXPECT_EQ(error.line(), bad.line) << bad.what << ": " << error.what();
    EXPECT_NE(std::string(error.what()).find(bad.message), std::string::npos)
        << bad.what << ": " << error.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, MiswiredDeployment,
    ::testing::Values(
        BadWiring{"missing plugin", "<component name=\"a\" plugin=\"no_such_plugin\"/>", 3, "libfoothold_no_such_plugin.so not found"},
        BadWiring{"unknown parameter", "<component name=\"pd\" plugin=\"joint_pd\">\n<param name=\"gain\" value=\"1\"/>\n</component>", 4, "has no parameter 'gain'; its parameters: kp, kd"},
        BadWiring{"parameter out of range", "<component name=\"pd\" plugin=\"joint_pd\">\n<param name=\"joints\" value=\"0\"/>\n</component>", 4, "parameter 'joints': value '0'"},
        BadWiring{"parameter not a number", "<component name=\"pd\" plugin=\"joint_pd\">\n<param name=\"kp\" value=\"1 two\"/>\n</component>", 4, "expected a finite real list"},
        BadWiring{"remap of an unknown port", "<component name=\"pd\" plugin=\"joint_pd\">\n<remap port=\"state\" topic=\"x\"/>\n</component>", 3, "has no port 'state' to remap; its ports: robot_state, joint_command"},
        BadWiring{"two writers", "<component name=\"a\" plugin=\"joint_pd\"/>\n<component name=\"b\" plugin=\"joint_pd\"/>", 4, "topic 'joint_command' has two writers"},
        BadWiring{"type mismatch", "<component name=\"a\" plugin=\"joint_pd\">\n<remap port=\"joint_command\" topic=\"robot_state\"/>\n</component>", 3, "is used with two types"},
        BadWiring{"loop without delay", "<component name=\"a\" plugin=\"effort_limiter\">\n<remap port=\"joint_command\" topic=\"loop\"/>\n<remap port=\"joint_command_raw\" topic=\"loop2\"/>\n</component>\n<component name=\"b\" plugin=\"effort_limiter\">\n<remap port=\"joint_command\" topic=\"loop2\"/>\n<remap port=\"joint_command_raw\" topic=\"loop\"/>\n</component>", 2, "loop without delay"}),
    [](const ::testing::TestParamInfo<BadWiring>& param_info) {
      std::string name = param_info.param.what;
      for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

TEST(MiswiredDeploymentConfigure, ConfigureFailureNamesTheComponent) {
  const std::string xml =
      "<deployment name=\"t\">\n<process name=\"p\">\n<component name=\"pd\" plugin=\"joint_pd\">\n"
      "<param name=\"joints\" value=\"2\"/>\n<param name=\"kp\" value=\"1 2 3\"/>\n</component>\n"
      "</process>\n</deployment>\n";
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  Executor executor(parse_deployment(xml, "c.xml", "/tmp"), options);
  try {
    executor.setup();
    FAIL() << "accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("configure of component 'pd' failed: parameter 'kp' has 3 values"),
              std::string::npos) << error.what();
  }
}

TEST(ShippedDeployments, AreValidAndWire) {
  for (const char* file : {"deploy/pendulum_hold.xml", "test/deployments/pipeline3.xml"}) {
    ExecutorOptions options;
    options.use_dds = false;
    options.verbose = false;
    Executor executor(load_deployment(std::string(FOOTHOLD_SOURCE_DIR) + "/" + file), options);
    EXPECT_NO_THROW(executor.setup()) << file;
  }
}

// A secured deployment whose credentials are missing (and not to be created) fails before any
// participant exists, naming the missing file and the command that makes them.
TEST(SecuredDeployment, MissingCredentialsAreNamed) {
  Deployment deployment = parse_deployment(
      "<deployment name=\"t\" period=\"0.001\">\n<security dir=\"no/such/dir\"/>\n" + kPlant +
          "\n</deployment>\n",
      "secure.xml", "/tmp");
  ExecutorOptions options;
  options.verbose = false;
  Executor executor(deployment, options);
  try {
    executor.setup();
    FAIL() << "a secured deployment started without credentials";
  } catch (const std::runtime_error& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("/tmp/no/such/dir/ca.cert.pem is missing"), std::string::npos) << what;
    EXPECT_NE(what.find("foothold security init"), std::string::npos) << what;
  }
}

// <arg> values reach the parameters that use them; --set overrides args and parameters, and
// names what the file does not have.
TEST(DeploymentArgs, AreSubstitutedAndOverridden) {
  const std::string xml = wrap(
      "<arg name=\"gain\" value=\"200\"/>\n<process name=\"p\">\n"
      "<component name=\"a\" plugin=\"x\">\n<param name=\"kp\" value=\"$(gain) $(gain)\"/>\n"
      "<param name=\"note\" value=\"$$5\"/>\n</component>\n</process>");
  EXPECT_EQ(parse_deployment(xml, "t.xml", "/tmp").find_component("a")->parameters.at("kp").value, "200 200");
  EXPECT_EQ(parse_deployment(xml, "t.xml", "/tmp").find_component("a")->parameters.at("note").value, "$5");
  DeploymentOverrides overrides;
  overrides.add("gain=50");
  overrides.add("a.kd=3");
  const Deployment d = parse_deployment(xml, "t.xml", "/tmp", overrides);
  EXPECT_EQ(d.find_component("a")->parameters.at("kp").value, "50 50");
  EXPECT_EQ(d.find_component("a")->parameters.at("kd").value, "3");
  DeploymentOverrides unknown_arg;
  unknown_arg.add("gian=1");
  EXPECT_THROW(parse_deployment(xml, "t.xml", "/tmp", unknown_arg), DeploymentError);
  DeploymentOverrides unknown_component;
  unknown_component.add("b.kp=1");
  try {
    parse_deployment(xml, "t.xml", "/tmp", unknown_component);
    FAIL() << "an unknown component was accepted";
  } catch (const DeploymentError& error) {
    EXPECT_NE(std::string(error.what()).find("--set b.kp=1: no component 'b'"), std::string::npos) << error.what();
  }
  EXPECT_THROW(DeploymentOverrides().add("=3"), std::invalid_argument);
  EXPECT_THROW(DeploymentOverrides().add("a.b.c=3"), std::invalid_argument);
}
