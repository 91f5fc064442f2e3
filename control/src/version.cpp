// version.cpp - the library's version string.
namespace control {
/// Version of the control library, for reports and database metadata.
const char* version() {
  return "0.1";
}
}  // namespace control
