// cmd_db.cpp - `crowdctl db ...`: the example database (control/). `db eval` is in cmd_db_eval.cpp.
//
// [SECTION] Helpers
// [SECTION] db build
// [SECTION] db info / export / import / rebuild
// [SECTION] db query
// [SECTION] Registration
#include <cairo.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "content/library.h"
#include "control/database.h"
#include "control/default_db.h"
#include "control/mmg.h"
#include "control/query.h"
#include "control/synth.h"
#include "sim/file_io.h"

namespace crowdctl {
void register_db_eval(CLI::App& db);       // cmd_db_eval.cpp
void register_db_realhands(CLI::App& db);  // cmd_db_realhands.cpp

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// [SECTION] Helpers

[[noreturn]] void db_fail(const std::string& message) {
  std::cerr << "crowdctl db: " << message << "\n";
  throw CLI::RuntimeError(1);
}

control::Progress stderr_progress(const char* what) {
  return [what](std::int64_t done, std::int64_t total) {
    std::fprintf(stderr, "\r%s: %lld / %lld", what, static_cast<long long>(done),
                 static_cast<long long>(total));
    if (done >= total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
}

control::Database open_db(const std::string& path, control::OpenMode mode) {
  control::Database db;
  if (control::Status s = control::Database::open(path, mode, &db); !s) db_fail(s.message());
  if (!db.notice().empty()) std::cerr << "crowdctl db: " << db.notice() << "\n";
  return db;
}

// [SECTION] db build

struct BuildOpts {
  std::string out;
  int per_style = 3;
  int agents = 40;
  std::uint64_t seed = 1;
  std::vector<std::string> styles;
  std::int64_t max_recordings = 0;
  bool force = false;
};

void run_build(const BuildOpts& o) {
  std::error_code ec;
  if (fs::exists(o.out, ec)) {
    if (!o.force) db_fail(o.out + ": exists; pass --force to replace it");
    // Only replace our own databases (or an empty file): never a foreign file.
    control::Database probe;
    control::Status s = control::Database::open(o.out, control::OpenMode::ReadOnly, &probe);
    if (!s && fs::file_size(o.out, ec) > 0)
      db_fail(o.out + ": refusing to replace a file that is not a crowdctl database (" +
              s.message() + ")");
  }
  // Build into a unique new file next to the output and rename it over the output at the
  // end: a killed or failed build leaves the old database as it was, and concurrent builds
  // of the same output never share a file (the last to finish wins, each one complete).
  sim::AtomicFile out;
  if (auto s = out.open(o.out); !s) db_fail(s.message());
  const std::string tmp = out.temp_path();
  auto remove_journals = [&ec](const std::string& f) {
    fs::remove(f + "-wal", ec);
    fs::remove(f + "-shm", ec);
  };
  control::DefaultBuildParams p;
  p.gestures_per_style = o.per_style;
  p.agents = o.agents;
  p.seed = o.seed;
  p.styles = o.styles;
  p.max_recordings = o.max_recordings;
  p.bulk_load = true;  // a new private file, renamed into place only when complete
  control::DefaultBuildStats st;
  {
    control::Database db;
    control::Status s = control::Database::open(tmp, control::OpenMode::Create, &db);
    if (s) s = control::build_default_database(db, p, stderr_progress("db build"), &st);
    db.close();  // the last connection: checkpoints and removes the build's WAL
    if (!s) {
      remove_journals(tmp);
      db_fail(s.message());  // `out` removes the temporary file
    }
  }
  remove_journals(tmp);
  if (fs::exists(o.out, ec)) {
    // The old file's write-ahead log must not outlive it (it would be applied to the new
    // file): closing the last connection of a read-write open checkpoints and removes it.
    control::Database old;
    if (control::Database::open(o.out, control::OpenMode::ReadWrite, &old)) old.close();
    if (fs::exists(o.out + "-wal", ec) && fs::file_size(o.out + "-wal", ec) > 0)
      db_fail(o.out +
              ": in use by another process (its write-ahead log is not empty); "
              "close it and run the build again (the new build is discarded)");
  }
  if (auto s = out.commit(); !s) db_fail(s.message());
  remove_journals(o.out);
  std::printf(
      "%s: synthetic default database: %lld clips, %lld recordings from %lld designer styles "
      "in %.2f s (clips+motion fits %.2f s, gestures+features %.2f s)\n",
      o.out.c_str(), static_cast<long long>(st.clips), static_cast<long long>(st.recordings),
      static_cast<long long>(st.styles), st.seconds_total, st.seconds_clips, st.seconds_gestures);
}

// [SECTION] db info / export / import / rebuild

void run_info(const std::string& path, bool as_json) {
  control::Database db = open_db(path, control::OpenMode::ReadOnly);
  control::DbMeta m;
  std::int64_t nd = 0, nc = 0, nr = 0, nf = 0, nm = 0;
  if (auto s = db.meta(&m); !s) db_fail(s.message());
  if (auto s = db.counts(&nd, &nc, &nr, &nf, &nm); !s) db_fail(s.message());
  std::vector<control::DesignerRow> ds;
  std::vector<control::ClipRow> cs;
  std::vector<control::RecordingRow> rs;
  if (auto s = db.list_designers(&ds); !s) db_fail(s.message());
  if (auto s = db.list_clips(&cs); !s) db_fail(s.message());
  if (auto s = db.list_recordings(&rs); !s) db_fail(s.message());
  std::map<std::int64_t, std::string> clip_label;
  for (const auto& c : cs) clip_label[c.id] = c.label;
  std::map<std::string, int> per_label;
  std::map<std::int64_t, int> per_designer;
  for (const auto& r : rs) {
    per_label[r.clip_id ? clip_label[r.clip_id] : "(no clip)"]++;
    per_designer[r.designer_id]++;
  }
  bool stale = m.feature_version != control::kFeatureVersion || nf < nr;
  if (as_json) {
    json j = {{"file", path},
              {"schema_version", m.schema_version},
              {"feature_version", m.feature_version},
              {"program_feature_version", control::kFeatureVersion},
              {"features_stale", stale},
              {"synthetic", m.synthetic},
              {"provenance", m.provenance},
              {"created", m.created},
              {"designers", nd},
              {"clips", nc},
              {"recordings", nr},
              {"features", nf},
              {"motions", nm}};
    json labels = json::object();
    for (const auto& [l, n] : per_label) labels[l] = n;
    j["recordings_per_label"] = labels;
    json des = json::array();
    for (const auto& d : ds)
      des.push_back({{"name", d.name},
                     {"synthetic", d.synthetic},
                     {"priority", d.priority},
                     {"recordings", per_designer[d.id]}});
    j["designer_list"] = des;
    std::cout << j.dump(1) << "\n";
    return;
  }
  std::printf("%s\n  schema version %d, feature version %d (program: %d)%s\n", path.c_str(),
              m.schema_version, m.feature_version, control::kFeatureVersion,
              stale ? "  -> features stale: run `crowdctl db rebuild`" : "");
  std::printf("  %s, created %s\n  provenance: %s\n",
              m.synthetic ? "SYNTHETIC content" : "recorded content", m.created.c_str(),
              m.provenance.c_str());
  std::printf("  %lld designers, %lld clips, %lld recordings, %lld feature rows, %lld motions\n",
              static_cast<long long>(nd), static_cast<long long>(nc), static_cast<long long>(nr),
              static_cast<long long>(nf), static_cast<long long>(nm));
  std::printf("  designers:\n");
  for (const auto& d : ds)
    std::printf("    %-28s %s priority %.2f, %d recordings\n", d.name.c_str(),
                d.synthetic ? "synthetic" : "real     ", d.priority, per_designer[d.id]);
  std::printf("  recordings per label:\n");
  for (const auto& [l, n] : per_label) std::printf("    %-16s %d\n", l.c_str(), n);
}

/// Rebuilds derived data; returns the number of rows that could not be rebuilt (each listed
/// on stderr with what to do about it). The other rows are rebuilt and committed.
std::size_t do_rebuild(control::Database& db, bool force) {
  std::vector<std::string> skipped;
  if (auto s = db.rebuild_motions(control::standard_motion_fitter(), control::kMotionFitVersion,
                                  force, stderr_progress("motions"), &skipped);
      !s)
    db_fail(s.message());
  std::int64_t n = 0;
  if (auto s = db.rebuild_features(control::standard_featurizer(), control::kFeatureVersion, force,
                                   stderr_progress("features"), &n, &skipped);
      !s)
    db_fail(s.message());
  std::printf("%s: features of %lld recordings rebuilt (feature version %d)\n", db.path().c_str(),
              static_cast<long long>(n), control::kFeatureVersion);
  if (!skipped.empty()) {
    std::fprintf(stderr,
                 "crowdctl db: %s: %zu rows cannot be rebuilt and are left out of queries:\n",
                 db.path().c_str(), skipped.size());
    for (const auto& m : skipped) std::fprintf(stderr, "  %s\n", m.c_str());
    std::fprintf(stderr,
                 "crowdctl db: remove them with `crowdctl db delete --db %s --recording ID` "
                 "(or --clip ID)\n",
                 db.path().c_str());
  }
  return skipped.size();
}

// Imports one recording file (ours, evemu, MMG) as an example of a clip by a designer.
struct ImportOpts {
  std::string db, input, clip, designer;
  bool no_rebuild = false;
  bool allow_duplicates = false;  ///< --allow-duplicates: import recordings equal to stored ones
  control::EvemuOptions evemu;
};

void import_recording(control::Database& d, const ImportOpts& o) {
  control::Recording rec;
  std::vector<std::string> warnings;
  if (auto s = control::load_any_recording(o.input, &rec, nullptr, o.evemu, &warnings); !s)
    db_fail(s.message());
  for (const auto& w : warnings) std::fprintf(stderr, "db import: warning: %s\n", w.c_str());
  // --clip: a clip name, or a label that exactly one clip carries.
  std::int64_t cid = 0;
  std::string clip = o.clip;
  if (!d.find_clip(clip, &cid)) {
    std::vector<control::ClipRow> clips;
    if (auto s = d.list_clips(&clips); !s) db_fail(s.message());
    std::vector<std::string> named;
    for (const auto& c : clips)
      if (c.label == o.clip) named.push_back(c.name);
    if (named.empty())
      db_fail(o.db + ": no clip named or labelled '" + o.clip + "' (see `crowdctl db info --db " +
              o.db + "`)");
    if (named.size() > 1) {
      std::string list;
      for (const auto& n : named) list += (list.empty() ? "" : ", ") + n;
      db_fail(o.db + ": label '" + o.clip + "' is carried by " + std::to_string(named.size()) +
              " clips (" + list + "); pass one clip name with --clip");
    }
    clip = named.front();
  }
  rec.meta.clip = clip;
  if (!o.designer.empty()) rec.meta.designer = o.designer;
  if (rec.meta.designer.empty())
    db_fail(o.input + ": the recording names no designer; pass --designer");
  std::int64_t id = 0;
  const control::Featurizer feat = control::standard_featurizer();
  if (auto s = d.add_recording(rec, &id, &feat); !s) db_fail(o.input + ": " + s.message());
  std::printf("%s: imported %s as recording %lld (clip %s, designer %s, %zu events)\n",
              o.db.c_str(), o.input.c_str(), static_cast<long long>(id), clip.c_str(),
              rec.meta.designer.c_str(), rec.events.size());
}

void add_evemu_options(CLI::App* c, control::EvemuOptions* e) {
  c->add_option("--dpi", e->screen_dpi,
                "evemu files: screen pixels per inch of the converted recording [1, 2000]")
      ->check(cli::Real(1.0, 2000.0))
      ->capture_default_str();
  c->add_option("--device-width-mm", e->device_width_mm,
                "evemu files: width of the touch area in mm, used when the device states no "
                "resolution [1, 5000]")
      ->check(cli::Real(1.0, 5000.0, "mm"))
      ->capture_default_str();
}

// [SECTION] db query

void collect_files(const std::string& p, std::vector<std::string>* out) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    std::vector<std::string> found;
    for (auto it = fs::recursive_directory_iterator(p, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (!it->is_regular_file(ec)) continue;
      std::string ext = it->path().extension().string();
      if (ext == ".json" || ext == ".jsonl" || ext == ".events")
        found.push_back(it->path().string());
    }
    std::sort(found.begin(), found.end());
    out->insert(out->end(), found.begin(), found.end());
  } else {
    out->push_back(p);
  }
}

/// Draws the gesture ink and the answer's crowd motion (group means over time, end
/// covariance ellipses) in the crowd's local frame. The PNG is written atomically (complete or
/// absent, sim/file_io.h).
sim::Status draw_answer_png(const std::string& path, const control::Gesture& g,
                            const control::QueryAnswer& a, const std::string& title) {
  const int W = 640, H = 640;
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  // Extent: gesture and motion, at least +-3 spreads.
  double ext = 3;
  for (const auto& tr : g.tracks)
    for (auto p : tr.p) ext = std::max({ext, std::fabs(p.x) * 1.1, std::fabs(p.y) * 1.1});
  for (const auto& gr : a.motion.groups)
    for (const auto& s : gr.steps)
      ext = std::max({ext, std::fabs(s.mean.x) * 1.2, std::fabs(s.mean.y) * 1.2});
  ext = std::min(ext, 50.0);
  double sc = (W / 2 - 30) / ext;
  auto X = [&](double x) { return W / 2 + x * sc; };
  auto Y = [&](double y) { return H / 2 - y * sc; };
  // Grid: unit circles (the crowd's spread).
  cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
  cairo_set_line_width(cr, 1);
  for (int r = 1; r <= static_cast<int>(ext); ++r) {
    cairo_arc(cr, X(0), Y(0), r * sc, 0, 2 * M_PI);
    cairo_stroke(cr);
  }
  // Crowd motion groups.
  const double colors[4][3] = {
      {0.85, 0.3, 0.1}, {0.1, 0.5, 0.85}, {0.2, 0.65, 0.2}, {0.6, 0.2, 0.7}};
  for (std::size_t gi = 0; gi < a.motion.groups.size(); ++gi) {
    const auto& gr = a.motion.groups[gi];
    const double* c = colors[gi % 4];
    cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.8);
    cairo_set_line_width(cr, 3);
    for (std::size_t i = 0; i < gr.steps.size(); ++i) {
      auto m = gr.steps[i].mean;
      if (i == 0)
        cairo_move_to(cr, X(m.x), Y(m.y));
      else
        cairo_line_to(cr, X(m.x), Y(m.y));
    }
    cairo_stroke(cr);
    for (std::size_t i : {std::size_t(0), gr.steps.size() - 1}) {
      if (gr.steps.empty()) break;
      const auto& s = gr.steps[i];
      double tr = s.cov.trace(), det = s.cov.det();
      double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
      double l1 = tr / 2 + disc, l2 = std::max(1e-9, tr / 2 - disc);
      double ang = std::atan2(l1 - s.cov.xx, s.cov.xy == 0 ? 1e-12 : s.cov.xy);
      if (std::fabs(s.cov.xy) < 1e-12) ang = s.cov.xx >= s.cov.yy ? 0 : M_PI / 2;
      cairo_save(cr);
      cairo_translate(cr, X(s.mean.x), Y(s.mean.y));
      cairo_rotate(cr, -ang);
      cairo_scale(cr, std::sqrt(l1) * sc, std::sqrt(l2) * sc);
      cairo_arc(cr, 0, 0, 1, 0, 2 * M_PI);
      cairo_restore(cr);
      cairo_set_line_width(cr, i == 0 ? 1 : 2.5);
      cairo_stroke(cr);
    }
  }
  // Gesture ink.
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 2);
  for (const auto& tr : g.tracks) {
    for (std::size_t i = 0; i < tr.p.size(); ++i) {
      if (i == 0)
        cairo_move_to(cr, X(tr.p[i].x), Y(tr.p[i].y));
      else
        cairo_line_to(cr, X(tr.p[i].x), Y(tr.p[i].y));
    }
    cairo_stroke(cr);
    if (!tr.p.empty()) {
      cairo_arc(cr, X(tr.p[0].x), Y(tr.p[0].y), 4, 0, 2 * M_PI);
      cairo_fill(cr);
    }
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 14);
  char line[256];
  std::snprintf(line, sizeof line, "%s: %s %s  conf %.2f  d1 %.2f / T %.2f", title.c_str(),
                control::answer_status_name(a.status),
                a.status == control::AnswerStatus::Accepted ? a.label.c_str() : a.guess.c_str(),
                a.confidence, a.nearest_distance, a.threshold);
  cairo_move_to(cr, 10, 20);
  cairo_show_text(cr, line);
  cairo_move_to(cr, 10, H - 12);
  cairo_show_text(cr,
                  "black: gesture (crowd frame, circles = spreads); colour: answered crowd motion");
  cairo_destroy(cr);
  sim::AtomicFile out;
  sim::Status s = out.open(path);
  if (s) {
    const cairo_status_t st = cairo_surface_write_to_png(surf, out.temp_path().c_str());
    s = st == CAIRO_STATUS_SUCCESS
            ? out.commit()
            : sim::Status::Error(path + ": cannot write PNG (" + cairo_status_to_string(st) + ")");
  }
  cairo_surface_destroy(surf);
  return s;
}

struct QueryOpts {
  std::string db;
  std::vector<std::string> paths;
  bool json = false;
  bool verbose = false;
  std::string png_dir;
  int k = 5;
  double factor = control::QueryParams().threshold_factor;
  control::EvemuOptions evemu;
};

void run_query(const QueryOpts& o) {
  control::Database db = open_db(o.db, control::OpenMode::ReadOnly);
  control::QueryParams qp;
  qp.k = o.k;
  qp.threshold_factor = o.factor;
  control::QueryEngine engine;
  if (auto s = engine.load(db, qp); !s) db_fail(s.message());
  control::DbMeta meta;
  const bool stale = db.meta(&meta) && meta.feature_version != control::kFeatureVersion;
  if (stale)  // the engine reads only features of this program's version
    std::fprintf(stderr,
                 "crowdctl db: warning: %s: features are stale (stored version %d, this program "
                 "computes %d): run `crowdctl db rebuild --db %s`\n",
                 o.db.c_str(), meta.feature_version, control::kFeatureVersion, o.db.c_str());
  if (engine.size() == 0)
    db_fail(o.db + (stale ? ": no example has features of the current version"
                          : ": the database holds no examples"));
  std::int64_t stored = 0;
  if (auto s = db.counts(nullptr, nullptr, &stored, nullptr, nullptr); s && stored > engine.size())
    std::fprintf(stderr,
                 "crowdctl db: warning: %s: %lld of %lld recordings have no usable features or "
                 "crowd motion and are left out (`crowdctl db rebuild --db %s` lists them)\n",
                 o.db.c_str(), static_cast<long long>(stored - engine.size()),
                 static_cast<long long>(stored), o.db.c_str());
  std::vector<std::string> files;
  for (const auto& p : o.paths) collect_files(p, &files);
  if (files.empty()) db_fail("no .json/.jsonl/.events files found in the given paths");
  if (!o.png_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.png_dir, ec);
  }
  json jfiles = json::array(), jerrors = json::array();
  int accepted = 0, unknown = 0, errors = 0;
  std::map<std::string, int> taken_as;                          // accepted label -> count
  std::map<std::string, std::map<std::string, int>> by_symbol;  // file's own label -> answer
  double total_ms = 0;
  for (std::size_t fi = 0; fi < files.size(); ++fi) {
    const std::string& f = files[fi];
    control::Recording rec;
    std::string own_label;
    std::vector<std::string> warnings;
    control::Status s = control::load_any_recording(f, &rec, &own_label, o.evemu, &warnings);
    if (!o.json)
      for (const auto& w : warnings) std::fprintf(stderr, "db query: warning: %s\n", w.c_str());
    control::QueryAnswer a;
    auto t0 = std::chrono::steady_clock::now();
    if (s) s = engine.answer_recording(rec, &a);
    total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!s) {
      ++errors;
      jerrors.push_back({{"file", f}, {"error", s.message()}});
      if (!o.json) std::fprintf(stderr, "%s: error: %s\n", f.c_str(), s.message().c_str());
      continue;
    }
    bool acc = a.status == control::AnswerStatus::Accepted;
    (acc ? accepted : unknown)++;
    if (acc) taken_as[a.label]++;
    if (!own_label.empty()) by_symbol[own_label][acc ? a.label : "unknown"]++;
    json jf = {{"file", f},
               {"status", control::answer_status_name(a.status)},
               {"label", acc ? json(a.label) : json(nullptr)},
               {"guess", a.guess},
               {"confidence", a.confidence},
               {"nearest_distance", a.nearest_distance},
               {"threshold", a.threshold}};
    if (!own_label.empty()) jf["file_label"] = own_label;
    if (o.verbose || files.size() == 1) {
      json nb = json::array();
      for (const auto& n : a.neighbours)
        nb.push_back({{"recording_id", n.recording_id},
                      {"clip_id", n.clip_id},
                      {"label", n.label},
                      {"synthetic", n.synthetic},
                      {"distance", n.distance},
                      {"weight", n.weight}});
      jf["neighbours"] = nb;
      if (acc) jf["motion"] = json::parse(sim::motion_to_json(a.motion), nullptr, false);
    }
    if (o.json) {
      jfiles.push_back(jf);
    } else {
      std::printf("%s: %s %s (confidence %.2f, nearest %.3f, threshold %.3f)\n", f.c_str(),
                  control::answer_status_name(a.status),
                  acc ? a.label.c_str() : ("(nearest: " + a.guess + ")").c_str(), a.confidence,
                  a.nearest_distance, a.threshold);
      if (o.verbose || files.size() == 1)
        for (const auto& n : a.neighbours)
          std::printf("    neighbour recording %lld  %-12s %s d=%.3f w=%.3f\n",
                      static_cast<long long>(n.recording_id), n.label.c_str(),
                      n.synthetic ? "synthetic" : "real", n.distance, n.weight);
      if (acc && (o.verbose || files.size() == 1))
        std::printf("    crowd motion: %d groups, %d steps, %.2f s\n", a.motion.num_groups(),
                    a.motion.steps, a.motion.duration);
    }
    if (!o.png_dir.empty()) {
      control::Gesture g;
      if (control::recording_to_gesture(rec, &g, qp.stream)) {
        std::string png = (fs::path(o.png_dir) / (fs::path(f).stem().string() + ".png")).string();
        sim::Status ps = sim::check_output_not_input(png, {f, o.db}, "--png");
        if (ps) ps = draw_answer_png(png, g, a, fs::path(f).filename().string());
        if (!ps) {  // counted as a failed file: the exit code says so
          ++errors;
          jerrors.push_back({{"file", f}, {"error", ps.message()}});
          std::fprintf(stderr, "%s: error: %s\n", f.c_str(), ps.message().c_str());
        }
      }
    }
    if (files.size() > 20 && !o.json && (fi + 1) % 100 == 0)
      std::fprintf(stderr, "db query: %zu / %zu\n", fi + 1, files.size());
  }
  int answered = accepted + unknown;
  double rejected_fraction = answered ? static_cast<double>(unknown) / answered : 0.0;
  json summary = {{"files", files.size()},
                  {"answered", answered},
                  {"accepted", accepted},
                  {"unknown", unknown},
                  {"errors", errors},
                  {"rejected_fraction", rejected_fraction},
                  {"threshold", engine.threshold()},
                  {"examples", engine.size()},
                  {"index", control::knn_method_name(engine.index().method())},
                  {"mean_query_ms", answered ? total_ms / answered : 0.0}};
  json jt = json::object();
  for (const auto& [l, n] : taken_as) jt[l] = n;
  summary["accepted_as"] = jt;
  if (!by_symbol.empty()) {
    json bs = json::object();
    for (const auto& [sym, m] : by_symbol) {
      json x = json::object();
      for (const auto& [l, n] : m) x[l] = n;
      bs[sym] = x;
    }
    summary["by_file_label"] = bs;
  }
  if (o.json) {
    std::cout << json{{"files", jfiles}, {"errors", jerrors}, {"summary", summary}}.dump(1) << "\n";
    if (errors > 0) throw CLI::RuntimeError(1);
    return;
  }
  std::printf(
      "\n%d files: %d accepted, %d unknown (rejected_fraction %.3f), %d errors; "
      "threshold %.3f over %d examples (%s index)\n",
      static_cast<int>(files.size()), accepted, unknown, rejected_fraction, errors,
      engine.threshold(), engine.size(), control::knn_method_name(engine.index().method()));
  if (!taken_as.empty()) {
    std::printf("accepted as:");
    for (const auto& [l, n] : taken_as) std::printf(" %s %d,", l.c_str(), n);
    std::printf("\n");
  }
  if (errors > 0) {
    std::fprintf(stderr, "crowdctl db: query: %d of %zu files failed\n", errors, files.size());
    throw CLI::RuntimeError(1);
  }
}

// [SECTION] db calibrate (synthetic data only)

void run_calibrate(const std::string& path, int negatives, std::uint64_t seed, bool as_json) {
  control::Database db = open_db(path, control::OpenMode::ReadOnly);
  control::QueryEngine engine;
  if (auto s = engine.load(db); !s) db_fail(s.message());
  // Positives: held-out gestures (a seed the build did not use) of every library clip, one
  // per designer style. Negatives: synthetic doodles. No real data is used.
  std::vector<control::Recording> pos;
  std::vector<std::string> labels;
  std::size_t ci = 0;
  for (const auto& spec : content::clip_library()) {
    sim::CrowdClip clip;
    if (!content::make_clip(spec.name, 40, seed + ci++, &clip)) continue;
    for (const auto& st : control::designer_styles()) {
      auto recs =
          control::synthesize_gestures(clip, clip.label, st, 1, seed * 31 + ci * 7 + pos.size());
      for (auto& r : recs) {
        pos.push_back(std::move(r));
        labels.push_back(clip.label);
      }
    }
  }
  std::vector<control::Recording> neg = control::synthetic_doodles(negatives, seed);
  control::Calibration cal;
  if (auto s = control::calibrate_unknown_rule(engine, pos, labels, neg, &cal); !s)
    db_fail(s.message());
  if (as_json) {
    json rows = json::array();
    for (const auto& r : cal.rows)
      rows.push_back({{"factor", r.factor},
                      {"accept_positive", r.accept_positive},
                      {"correct_positive", r.correct_positive},
                      {"reject_negative", r.reject_negative}});
    std::cout << json{{"synthetic", true},
                      {"positives", cal.positives},
                      {"negatives", cal.negatives},
                      {"base_distance", engine.base_distance()},
                      {"best_factor", cal.best_factor},
                      {"rows", rows}}
                     .dump(1)
              << "\n";
    return;
  }
  std::printf(
      "unknown-gesture rule on SYNTHETIC data: %d held-out command gestures, %d doodles; "
      "base distance (p95 leave-one-out NN) %.3f\n",
      cal.positives, cal.negatives, engine.base_distance());
  std::printf(
      "chosen: the factor rejecting most doodles while accepting >= %.0f%% of the commands\n",
      100 * cal.min_accept);
  std::printf("%8s %16s %17s %16s\n", "factor", "accept_commands", "correct_commands",
              "reject_doodles");
  for (const auto& r : cal.rows)
    std::printf("%8.3f %16.3f %17.3f %16.3f%s\n", r.factor, r.accept_positive, r.correct_positive,
                r.reject_negative,
                std::fabs(r.factor - cal.best_factor) < 1e-9 ? "  <- chosen" : "");
}

}  // namespace

// [SECTION] Registration

void register_db(CLI::App& app) {
  CLI::App* db = app.add_subcommand(
      "db", "The example database: build, info, export, import, delete, rebuild, query, eval");
  db->require_subcommand(1);

  static BuildOpts bo;
  CLI::App* build = db->add_subcommand("build",
                                       "Build the default (synthetic) database from scratch: "
                                       "library clips x synthetic designer styles");
  build->add_option("--out", bo.out, "Database file to create")->required();
  build
      ->add_option("--gestures-per-style", bo.per_style,
                   "Recordings per clip per designer style [1, 1000]")
      ->check(cli::Integer(1, 1000));
  build->add_option("--agents", bo.agents, "Characters per library clip [2, 2000]")
      ->check(cli::Integer(2, 2000));
  build->add_option("--seed", bo.seed, "Seed (the build is deterministic for a seed)")
      ->check(cli::Integer<std::uint64_t>());
  build->add_option("--styles", bo.styles, "Designer styles to use (default: all)")->delimiter(',');
  build
      ->add_option("--max-recordings", bo.max_recordings,
                   "Stop after this many recordings (0 = all)")
      ->check(cli::Integer<std::int64_t>(0));
  build->add_flag("--force", bo.force, "Replace an existing crowdctl database file");
  build->callback([] { run_build(bo); });

  static std::string info_db;
  static bool info_json = false;
  CLI::App* info = db->add_subcommand("info", "Show a database's metadata and contents");
  info->add_option("--db", info_db, "Database file")->required();
  info->add_flag("--json", info_json, "JSON output");
  info->callback([] { run_info(info_db, info_json); });

  static std::string ex_db, ex_out;
  CLI::App* ex =
      db->add_subcommand("export", "Export designers, clips, motions and recordings as JSON lines");
  ex->add_option("--db", ex_db, "Database file")->required();
  ex->add_option("--out", ex_out, "Output .jsonl file")->required();
  ex->callback([] {
    if (auto s =
            sim::check_output_not_input(ex_out, {ex_db, ex_db + "-wal", ex_db + "-shm"}, "--out");
        !s)
      db_fail(s.message());
    control::Database d = open_db(ex_db, control::OpenMode::ReadOnly);
    if (auto s = d.export_jsonl_file(ex_out); !s) db_fail(s.message());
    std::printf("%s: exported to %s\n", ex_db.c_str(), ex_out.c_str());
  });

  static ImportOpts io;
  CLI::App* im = db->add_subcommand(
      "import",
      "Import JSON lines from `db export`, or, with --clip, one recording (touch .jsonl, evemu "
      ".events, MMG .json) as an example of that clip; then rebuild derived data. A damaged or "
      "cut-short export imports nothing; unusable recordings and clips are rejected (listed "
      "with their line, exit code 1) and the rest imported");
  im->add_option("--db", io.db, "Database file (created if missing)")->required();
  im->add_option("input", io.input, "Input: a `db export` .jsonl file, or a recording with --clip")
      ->required();
  im->add_option("--clip", io.clip,
                 "Import the input as one recording of this clip (a clip name, or a label that "
                 "one clip carries)");
  im->add_option("--designer", io.designer,
                 "With --clip: the designer who drew it (default: the recording's own, e.g. "
                 "\"evemu:<device>\")");
  add_evemu_options(im, &io.evemu);
  im->add_flag("--no-rebuild", io.no_rebuild, "Do not recompute features and motions");
  im->add_flag("--allow-duplicates", io.allow_duplicates,
               "Import recordings equal to stored ones (by default a re-imported export's "
               "recordings are listed as duplicates and left out)");
  im->callback([] {
    const bool events =
        io.input.size() >= 7 && io.input.compare(io.input.size() - 7, 7, ".events") == 0;
    if (io.clip.empty() && (events || !io.designer.empty()))
      db_fail("importing one recording needs --clip NAME (and usually --designer NAME)");
    if (auto s = sim::check_output_not_input(io.db, {io.input}, "--db"); !s) db_fail(s.message());
    std::error_code ec;
    const bool created = !fs::exists(io.db, ec);
    control::Database d = open_db(io.db, control::OpenMode::Create);
    // An import that fails into a database it created leaves no empty database behind (one
    // that another process has meanwhile filled is kept).
    auto fail_import = [&](const std::string& message) {
      std::int64_t clips = -1, recordings = -1;
      const bool empty = created && d.counts(nullptr, &clips, &recordings, nullptr, nullptr) &&
                         clips == 0 && recordings == 0;
      d.close();
      if (empty)
        for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(io.db + suffix, ec);
      db_fail(message + (empty ? " (the new database " + io.db + " was removed)" : ""));
    };
    std::vector<std::string> rejected;
    if (!io.clip.empty()) {
      try {
        import_recording(d, io);
      } catch (const CLI::RuntimeError&) {  // said on stderr already
        if (d.is_open()) fail_import("nothing imported");
        throw;
      }
    } else {
      std::int64_t n = 0;
      control::ImportChecks checks{control::standard_featurizer(),
                                   control::standard_motion_fitter(), io.allow_duplicates};
      if (auto s = d.import_jsonl_file(io.input, &n, &checks, &rejected); !s)
        fail_import(s.message());
      for (const auto& r : rejected) std::fprintf(stderr, "crowdctl db: rejected: %s\n", r.c_str());
      std::int64_t clips = -1;
      if (created && n == 0 && d.counts(nullptr, &clips, nullptr, nullptr, nullptr) && clips == 0)
        fail_import(io.input + ": nothing imported");
      std::printf("%s: imported %lld recordings from %s; %zu rows rejected\n", io.db.c_str(),
                  static_cast<long long>(n), io.input.c_str(), rejected.size());
    }
    std::size_t skipped = io.no_rebuild ? 0 : do_rebuild(d, false);
    if (!rejected.empty() || skipped) throw CLI::RuntimeError(1);
  });

  static std::string del_db;
  static std::vector<std::int64_t> del_recordings, del_clips;
  CLI::App* del =
      db->add_subcommand("delete",
                         "Delete recordings (with their features) or clips (with their recordings, "
                         "features and motion) by id, e.g. the rows `db rebuild` lists");
  del->add_option("--db", del_db, "Database file")->required();
  del->add_option("--recording", del_recordings, "Recording id to delete (repeatable)")
      ->check(cli::Integer<std::int64_t>(1));
  del->add_option("--clip", del_clips, "Clip id to delete (repeatable)")
      ->check(cli::Integer<std::int64_t>(1));
  del->callback([] {
    if (del_recordings.empty() && del_clips.empty())
      db_fail("db delete: give --recording ID or --clip ID");
    control::Database d = open_db(del_db, control::OpenMode::ReadWrite);
    for (std::int64_t id : del_recordings) {
      if (auto s = d.delete_recording(id); !s) db_fail(del_db + ": " + s.message());
      std::printf("%s: recording %lld deleted\n", del_db.c_str(), static_cast<long long>(id));
    }
    for (std::int64_t id : del_clips) {
      if (auto s = d.delete_clip(id); !s) db_fail(del_db + ": " + s.message());
      std::printf("%s: clip %lld deleted with its recordings\n", del_db.c_str(),
                  static_cast<long long>(id));
    }
  });

  static std::string rb_db;
  static bool rb_force = false;
  CLI::App* rb = db->add_subcommand("rebuild",
                                    "Recompute features (stale feature version, or all with "
                                    "--force) and missing crowd-motion fits");
  rb->add_option("--db", rb_db, "Database file")->required();
  rb->add_flag("--force", rb_force, "Recompute everything");
  rb->callback([] {
    control::Database d = open_db(rb_db, control::OpenMode::ReadWrite);
    if (do_rebuild(d, rb_force) > 0) throw CLI::RuntimeError(1);
  });

  static QueryOpts qo;
  CLI::App* q = db->add_subcommand("query",
                                   "Answer recorded gestures: a recording (.jsonl), an evemu "
                                   "recording (.events), an MMG/Gester JSON file, or folders of "
                                   "them (recursive)");
  q->add_option("--db", qo.db, "Database file")->required();
  q->add_option("paths", qo.paths, "Files or folders")->required();
  q->add_flag("--json", qo.json,
              "JSON output: files[] {file, status, label, confidence, ...}, summary");
  q->add_flag("--verbose", qo.verbose, "Neighbours, weights and the crowd motion for every file");
  q->add_option("--png", qo.png_dir, "Folder to draw each answer into (<file>.png)");
  q->add_option("--k", qo.k, "Neighbours interpolated [1, 64]")->check(cli::Integer(1, 64));
  q->add_option(
       "--threshold-factor", qo.factor,
       "Unknown if nearest distance > factor * 95th percentile of leave-one-out NN distances "
       "(default from `db calibrate` on synthetic data)")
      ->check(cli::Real(0, 100, "", true));
  add_evemu_options(q, &qo.evemu);
  q->callback([] { run_query(qo); });

  static std::string cal_db;
  static int cal_neg = 500;
  static std::uint64_t cal_seed = 9001;
  static bool cal_json = false;
  CLI::App* cal = db->add_subcommand("calibrate",
                                     "Tune the unknown-gesture threshold factor on synthetic data: "
                                     "held-out command gestures vs synthetic doodles");
  cal->add_option("--db", cal_db, "Database file")->required();
  cal->add_option("--negatives", cal_neg, "Synthetic doodles [10, 100000]")
      ->check(cli::Integer(10, 100000));
  cal->add_option("--seed", cal_seed, "Seed of the held-out gestures and doodles")
      ->check(cli::Integer<std::uint64_t>());
  cal->add_flag("--json", cal_json, "JSON output");
  cal->callback([] { run_calibrate(cal_db, cal_neg, cal_seed, cal_json); });

  register_db_eval(*db);
  register_db_realhands(*db);
}
}  // namespace crowdctl
