// database_jsonl.cpp - export/import of the example database as JSON lines.
//
// Format (`crowdctl-db` export version 1), one JSON object a line:
//   {"type":"meta","format":"crowdctl-db","version":1,"schema_version":2,"synthetic":true,
//    "provenance":"...","created":"..."}                              (first line, required)
//   {"type":"designer","name":"...","synthetic":false,"priority":1.0}
//   {"type":"clip","name":"...","label":"...","provenance":"...","clip":{crowdclip JSON}}
//   {"type":"motion","clip":"<clip name>","fit_version":1,"motion":{crowdmotion JSON}}
//   {"type":"recording","designer":"<name>","clip":"<clip name or empty>",
//    "events":"<touch recording JSONL text>"}
// Features are derived and not exported; run `crowdctl db rebuild` after an import.
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "control/database.h"

namespace control {

namespace {
using nlohmann::json;

constexpr const char* kExportFormat = "crowdctl-db";
constexpr int kExportVersion = 1;

struct ImportData {
  DbMeta meta;
  std::vector<DesignerRow> designers;
  std::vector<std::pair<sim::CrowdClip, int>> clips;  // clip, line
  struct Motion {
    std::string clip;
    int fit_version;
    sim::CrowdMotion m;
    int line;
  };
  std::vector<Motion> motions;
  struct Rec {
    Recording rec;
    int line;
  };
  std::vector<Rec> recordings;
};

Status field_error(const std::string& where, const std::string& field, const std::string& what) {
  return Status::Error(where + ": field '" + field + "' " + what);
}

Status get_string(const json& j, const std::string& where, const char* key, std::string* out,
                  bool required = true) {
  auto it = j.find(key);
  if (it == j.end()) {
    if (!required) return Status::Ok();
    return field_error(where, key, "is missing (expected a string)");
  }
  if (!it->is_string()) return field_error(where, key, "must be a string");
  *out = it->get<std::string>();
  return Status::Ok();
}

Status parse_all(const std::string& text, const std::string& source, ImportData* out) {
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool have_meta = false;
  std::set<std::string> designer_names, clip_names;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::string where = source + ":" + std::to_string(lineno);
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) return Status::Error(where + ": not valid JSON");
    if (!j.is_object()) return Status::Error(where + ": expected a JSON object");
    std::string type;
    if (Status s = get_string(j, where, "type", &type); !s) return s;
    if (!have_meta && type != "meta")
      return Status::Error(where + ": the first line must be {\"type\":\"meta\",...} (got '" +
                           type + "')");
    if (type == "meta") {
      if (have_meta) return Status::Error(where + ": a second meta line");
      have_meta = true;
      std::string format;
      if (Status s = get_string(j, where, "format", &format); !s) return s;
      if (format != kExportFormat)
        return field_error(where, "format", "must be \"crowdctl-db\" (got \"" + format + "\")");
      auto v = j.find("version");
      if (v == j.end() || !v->is_number_integer())
        return field_error(where, "version", "must be an integer");
      if (v->get<std::int64_t>() > kExportVersion || v->get<std::int64_t>() < 1)
        return field_error(where, "version", "is " + v->dump() + "; this program reads version 1");
      auto syn = j.find("synthetic");
      if (syn != j.end() && !syn->is_boolean())
        return field_error(where, "synthetic", "must be true/false");
      out->meta.synthetic = syn != j.end() && syn->get<bool>();
      if (Status s = get_string(j, where, "provenance", &out->meta.provenance, false); !s) return s;
      if (Status s = get_string(j, where, "created", &out->meta.created, false); !s) return s;
    } else if (type == "designer") {
      DesignerRow d;
      if (Status s = get_string(j, where, "name", &d.name); !s) return s;
      if (d.name.empty()) return field_error(where, "name", "must not be empty");
      auto syn = j.find("synthetic");
      if (syn != j.end() && !syn->is_boolean())
        return field_error(where, "synthetic", "must be true/false");
      d.synthetic = syn != j.end() && syn->get<bool>();
      d.priority = d.synthetic ? kSyntheticDesignerPriority : kRealDesignerPriority;
      auto pr = j.find("priority");
      if (pr != j.end()) {
        if (!pr->is_number()) return field_error(where, "priority", "must be a number");
        d.priority = pr->get<double>();
        if (!(d.priority > 0) || !std::isfinite(d.priority) || d.priority > 1e6)
          return field_error(where, "priority", "must be in (0, 1e6]");
      }
      if (!designer_names.insert(d.name).second)
        return Status::Error(where + ": designer '" + d.name + "' listed twice");
      out->designers.push_back(std::move(d));
    } else if (type == "clip") {
      std::string name;
      if (Status s = get_string(j, where, "name", &name); !s) return s;
      auto c = j.find("clip");
      if (c == j.end() || !c->is_object())
        return field_error(where, "clip", "must be a crowdclip JSON object");
      sim::CrowdClip clip;
      if (Status s = sim::parse_clip_json(c->dump(), where + " (clip)", &clip); !s) return s;
      if (clip.name != name)
        return field_error(where, "name",
                           "'" + name + "' differs from the clip's own name '" + clip.name + "'");
      if (name.empty()) return field_error(where, "name", "must not be empty");
      if (!clip_names.insert(name).second)
        return Status::Error(where + ": clip '" + name + "' listed twice");
      out->clips.emplace_back(std::move(clip), lineno);
    } else if (type == "motion") {
      ImportData::Motion m;
      m.line = lineno;
      if (Status s = get_string(j, where, "clip", &m.clip); !s) return s;
      auto fv = j.find("fit_version");
      if (fv == j.end() || !fv->is_number_integer() || fv->get<std::int64_t>() < 1 ||
          fv->get<std::int64_t>() > 1000000)
        return field_error(where, "fit_version", "must be an integer >= 1");
      m.fit_version = fv->get<int>();
      auto mo = j.find("motion");
      if (mo == j.end() || !mo->is_object())
        return field_error(where, "motion", "must be a crowdmotion JSON object");
      Status ms = Status::Ok();
      try {  // sim's parser may throw (nlohmann out_of_range); never let it escape an import
        ms = sim::motion_from_json(mo->dump(), &m.m);
      } catch (const std::exception& e) {
        ms = Status::Error(e.what());
      }
      if (!ms) return Status::Error(where + ": motion: " + ms.message());
      if (!m.m.valid())
        return Status::Error(where + ": motion is not valid (NaN, weights, covariances)");
      if (!clip_names.count(m.clip))
        return field_error(where, "clip", "'" + m.clip + "' is not defined on an earlier line");
      out->motions.push_back(std::move(m));
    } else if (type == "recording") {
      ImportData::Rec r;
      r.line = lineno;
      std::string designer, clip, events;
      if (Status s = get_string(j, where, "designer", &designer); !s) return s;
      if (Status s = get_string(j, where, "clip", &clip, false); !s) return s;
      if (Status s = get_string(j, where, "events", &events); !s) return s;
      if (Status s = parse_recording(events, where + " (events)", &r.rec); !s) return s;
      if (r.rec.meta.designer != designer)
        return field_error(where, "designer",
                           "'" + designer + "' differs from the recording's session designer '" +
                               r.rec.meta.designer + "'");
      if (r.rec.meta.clip != clip)
        return field_error(
            where, "clip",
            "'" + clip + "' differs from the recording's session clip '" + r.rec.meta.clip + "'");
      out->recordings.push_back(std::move(r));
    } else {
      return field_error(
          where, "type",
          "'" + type + "' is unknown (expected meta, designer, clip, motion, recording)");
    }
  }
  if (!have_meta) return Status::Error(source + ": empty: no meta line");
  return Status::Ok();
}

}  // namespace

Status validate_jsonl(const std::string& text, const std::string& source_name, int* lines) {
  ImportData d;
  Status s = parse_all(text, source_name, &d);
  if (lines)
    *lines = static_cast<int>(1 + d.designers.size() + d.clips.size() + d.motions.size() +
                              d.recordings.size());
  return s;
}

Status Database::export_jsonl(std::string* out) const {
  if (!is_open()) return Status::Error("database not open");
  DbMeta m;
  if (Status s = meta(&m); !s) return s;
  std::vector<DesignerRow> designers;
  std::vector<ClipRow> clips;
  std::vector<RecordingRow> recs;
  std::vector<std::pair<std::int64_t, std::string>> motions;
  if (Status s = list_designers(&designers); !s) return s;
  if (Status s = list_clips(&clips); !s) return s;
  if (Status s = list_recordings(&recs, true); !s) return s;
  if (Status s = list_motions(kMotionFitVersion, &motions); !s) return s;
  std::ostringstream o;
  o << json{{"type", "meta"},
            {"format", kExportFormat},
            {"version", kExportVersion},
            {"schema_version", m.schema_version},
            {"synthetic", m.synthetic},
            {"provenance", m.provenance},
            {"created", m.created}}
           .dump()
    << "\n";
  std::map<std::int64_t, std::string> designer_name, clip_name;
  for (const auto& d : designers) {
    designer_name[d.id] = d.name;
    o << json{{"type", "designer"},
              {"name", d.name},
              {"synthetic", d.synthetic},
              {"priority", d.priority}}
             .dump()
      << "\n";
  }
  for (const auto& c : clips) {
    clip_name[c.id] = c.name;
    json cj = json::parse(c.clip_json, nullptr, false);
    if (cj.is_discarded())
      return Status::Error(path() + ": clip '" + c.name + "' holds invalid JSON");
    o << json{{"type", "clip"},
              {"name", c.name},
              {"label", c.label},
              {"provenance", c.provenance},
              {"clip", cj}}
             .dump()
      << "\n";
  }
  for (const auto& [cid, mj] : motions) {
    json mo = json::parse(mj, nullptr, false);
    if (mo.is_discarded())
      return Status::Error(path() + ": motion of clip " + std::to_string(cid) + " is invalid JSON");
    o << json{{"type", "motion"},
              {"clip", clip_name[cid]},
              {"fit_version", kMotionFitVersion},
              {"motion", mo}}
             .dump()
      << "\n";
  }
  for (const auto& r : recs) {
    o << json{{"type", "recording"},
              {"designer", designer_name[r.designer_id]},
              {"clip", r.clip_id ? clip_name[r.clip_id] : std::string()},
              {"events", r.jsonl}}
             .dump()
      << "\n";
  }
  *out = o.str();
  return Status::Ok();
}

Status Database::export_jsonl_file(const std::string& path_out) const {
  std::string text;
  if (Status s = export_jsonl(&text); !s) return s;
  std::ofstream f(path_out, std::ios::binary);
  if (!f) return Status::Error(path_out + ": cannot open for writing");
  f << text;
  f.close();
  if (!f) return Status::Error(path_out + ": write failed");
  return Status::Ok();
}

Status Database::import_jsonl(const std::string& text, const std::string& source_name,
                              std::int64_t* imported_recordings) {
  if (!is_open()) return Status::Error("database not open");
  ImportData d;
  if (Status s = parse_all(text, source_name, &d); !s) return s;
  std::int64_t n = 0;
  Status s = transaction([&]() -> Status {
    for (const auto& des : d.designers) {
      std::int64_t id;
      if (Status x = add_designer(des.name, des.synthetic, &id, des.priority); !x)
        return Status::Error(source_name + ": designer '" + des.name + "': " + x.message());
    }
    std::vector<ClipRow> existing;
    if (Status x = list_clips(&existing); !x) return x;
    std::map<std::string, const ClipRow*> by_name;
    for (const auto& c : existing) by_name[c.name] = &c;
    for (const auto& [clip, line] : d.clips) {
      auto it = by_name.find(clip.name);
      std::string where = source_name + ":" + std::to_string(line);
      if (it != by_name.end()) {
        if (it->second->clip_json != sim::clip_to_json(clip))
          return Status::Error(where + ": clip '" + clip.name +
                               "' already exists in the database with different data");
        continue;
      }
      std::int64_t id;
      if (Status x = add_clip(clip, &id); !x) return Status::Error(where + ": " + x.message());
    }
    for (const auto& m : d.motions) {
      std::int64_t cid;
      if (Status x = find_clip(m.clip, &cid); !x) return x;
      if (Status x = set_motion(cid, m.m, m.fit_version); !x)
        return Status::Error(source_name + ":" + std::to_string(m.line) + ": " + x.message());
    }
    for (const auto& r : d.recordings) {
      std::int64_t id;
      if (Status x = add_recording(r.rec, &id); !x)
        return Status::Error(source_name + ":" + std::to_string(r.line) + ": " + x.message());
      ++n;
    }
    if (d.meta.synthetic || !d.meta.provenance.empty()) {
      DbMeta cur;
      if (Status x = meta(&cur); !x) return x;
      std::int64_t recs = 0;
      if (Status x = counts(nullptr, nullptr, &recs, nullptr, nullptr); !x) return x;
      // An empty database takes the imported provenance; otherwise it is appended.
      bool fresh = recs == n;
      std::string prov = fresh ? d.meta.provenance
                               : cur.provenance + (cur.provenance.empty() ? "" : "; ") +
                                     "imported from " + source_name + ": " + d.meta.provenance;
      if (Status x =
              set_provenance(fresh ? d.meta.synthetic : (cur.synthetic && d.meta.synthetic), prov);
          !x)
        return x;
    }
    return Status::Ok();
  });
  if (s && imported_recordings) *imported_recordings = n;
  return s;
}

Status Database::import_jsonl_file(const std::string& path_in, std::int64_t* imported_recordings) {
  std::ifstream f(path_in, std::ios::binary);
  if (!f) return Status::Error(path_in + ": cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  return import_jsonl(ss.str(), path_in, imported_recordings);
}

}  // namespace control
