// version.cpp - the library's version string.
namespace sim {
/// Version of the sim library, for reports and database metadata.
const char* version() {
  return "0.1";
}
}  // namespace sim
