// schema.h - SQL of the example database's schema, one migration per version (private).
#pragma once
#include <string>

namespace control {

/// Written to meta('application') and PRAGMA application_id: how we recognise our files.
inline constexpr const char* kSchemaApplication = "crowdctl-gesture-db";
inline constexpr int kSchemaApplicationId = 0x43524F57;  // "CROW"

/// SQL that takes a database from schema version `version - 1` to `version` [1, kSchemaVersion].
const std::string& schema_migration_sql(int version);

}  // namespace control
