// version.cpp - the library's version string.
namespace mocap {
/// Version of the mocap library, for reports and database metadata.
const char* version() {
  return "0.1";
}
}  // namespace mocap
