// version.cpp - the library's version string.
namespace content {
/// Version of the content library, for reports and database metadata.
const char* version() {
  return "0.1";
}
}  // namespace content
