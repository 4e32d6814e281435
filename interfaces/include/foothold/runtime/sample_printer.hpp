// Prints any sample of a foothold topic type as YAML-like text, from the type's TypeObject:
// one printer for every type, kept in step with the IDL by construction.
#pragma once

#include <string>

namespace foothold::runtime {

class SamplePrinter {
 public:
  /// Throws std::runtime_error if `type_name` is not a foothold type.
  explicit SamplePrinter(const std::string& type_name);
  ~SamplePrinter();
  SamplePrinter(const SamplePrinter&) = delete;
  SamplePrinter& operator=(const SamplePrinter&) = delete;

  /// `sample` points to an instance of the generated C++ type.
  std::string print(void* sample);

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace foothold::runtime
