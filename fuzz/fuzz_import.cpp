// fuzz_import.cpp - libFuzzer target for the database's JSON-lines import path: validation of
// arbitrary text (every line type, cross references, embedded recordings and clips), and
// for inputs that validate, an import into an in-memory-sized temporary database.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "control/database.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > (1u << 20)) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  int lines = 0;
  control::Status v = control::validate_jsonl(text, "fuzz.jsonl", &lines);
  if (!v) {
    if (v.message().empty()) __builtin_trap();  // every error must say what is wrong
    return 0;
  }
  // Valid input: it must also import (or fail with a message) into a fresh database.
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("fuzz_import_" + std::to_string(::getpid()) + ".db"))
                                      .string();
  std::error_code ec;
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path + s, ec);
  control::Database db;
  if (!control::Database::open(path, control::OpenMode::Create, &db)) return 0;
  std::int64_t n = 0;
  control::Status s = db.import_jsonl(text, "fuzz.jsonl", &n);
  if (!s && s.message().empty()) __builtin_trap();
  if (s) {
    std::string out;
    if (!db.export_jsonl(&out)) __builtin_trap();  // what was imported exports again
  }
  return 0;
}
