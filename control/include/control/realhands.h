// realhands.h - the real-hands evaluation: natural gestures recorded by people on real touch
// devices (evemu files listed in a labels.csv), each answered with the controlled crowd placed
// where the gesture starts, the answer played on a simulated crowd, and the crowd's OUTCOME
// scored against what the hand meant (not the answer's label):
//   move       the crowd's centroid travels >= `min_travel` m, within `move_angle_deg` of
//              direction_deg (degrees counter-clockwise from east, y up as the screen shows it)
//   expand     spread ratio (RMS distance from the centroid, end / start) > `expand_ratio`
//   contract   spread ratio < `contract_ratio`
//   rotate_cw / rotate_ccw   the crowd turns by more than `rotate_deg` clockwise / counter-
//              clockwise as seen on screen (Procrustes angle of the agents about the centroid)
//   none       the crowd does not travel: the answer is unknown, or the centroid moves less
//              than `none_travel` m and the spread changes by less than `none_spread` (relative)
//   robustness answered or rejected without error
//   exclude    skipped
// Used by `crowdctl db realhands`; runs any recogniser (ours or a baseline of `db eval`).
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "control/database.h"
#include "control/eval.h"
#include "control/evemu.h"
#include "control/outcome.h"
#include "control/touch.h"

namespace control {

/// One row of labels.csv: file,intent,direction_deg,fingers,duration_s,source.
struct RealHandsCase {
  std::string file;          ///< relative to the set's folder
  std::string intent;        ///< move, expand, contract, rotate_cw, rotate_ccw, none, robustness
  double direction_deg = 0;  ///< for move: degrees counter-clockwise from east, y up
  bool has_direction = false;
  int fingers = 0;
  int line = 0;  ///< line in labels.csv
};

/// Reads DIR/labels.csv (header line first). Rows with intent "exclude" are kept (the
/// evaluation skips them). Errors name the file and line.
Status load_real_hands_labels(const std::string& dir, std::vector<RealHandsCase>* out);

struct RealHandsParams {
  EvemuOptions evemu;         ///< device units -> screen pixels (screen DPI, device width)
  double crowd_spread = 2.5;  ///< controlled crowd's RMS spread, m [> 0]
  double px_per_metre = 20;   ///< screen scale at zoom 1, pixels per metre [> 0]
  std::vector<double> zooms = {0.5, 1, 2};  ///< zoom factors (px per metre x zoom) [> 0]
  int agents = 40;                          ///< simulated crowd size [2, 2000]
  double sim_dt = 1.0 / 30;                 ///< simulation step, s (0, 0.25]
  double max_sim_time = 120;                ///< stop stepping after this long even if busy, s [> 0]
  double move_angle_deg = 30;               ///< move: largest angle from direction_deg [0, 180]
  double min_travel = 0.5;                  ///< move: smallest centroid travel, m [>= 0]
  double expand_ratio = 1.15;               ///< expand: spread ratio above this [> 1]
  double contract_ratio = 0.87;             ///< contract: spread ratio below this (0, 1)
  double rotate_deg = 20;                   ///< rotate: smallest turn, degrees [> 0]
  double none_travel = 0.5;                 ///< none: centroid travel below this, m [> 0]
  double none_spread = 0.10;                ///< none: |spread ratio - 1| below this [> 0]
};

/// What a recogniser does with one placed recording (EvalAnswer: rejected, label, motion).
using RealHandsAnswerer = std::function<Status(const Recording&, EvalAnswer*)>;

/// Whether an outcome fulfils the intent (`answered` = not unknown). "robustness" is always
/// true here (errors are counted before); unknown intents are false.
bool outcome_matches(const std::string& intent, double direction_deg, bool answered,
                     const CrowdOutcome& o, const RealHandsParams& p);

/// `agents` agents on a sunflower pattern in a disc whose RMS radius is `frame.spread`, centred
/// on `frame.centroid`; `motion` is commanded on all of them and the crowd stepped until it is
/// no longer busy (or max_sim_time). `start`/`end`: positions before and after.
Status simulate_motion(const sim::CrowdMotion& motion, const sim::CrowdFrame& frame,
                       const RealHandsParams& p, std::vector<Vec2>* start, std::vector<Vec2>* end);

/// A recording placed for the evaluation: the world scale px_per_metre * zoom, the crowd
/// (spread crowd_spread) centred where the recording's crowd was (evemu: the touch-down point).
Recording place_recording(const Recording& rec, double px_per_metre, double zoom,
                          double crowd_spread);

struct RealHandsResult {
  std::string file, intent, folder, device;
  double zoom = 1;
  bool error = false;
  std::string error_message;
  bool answered = false;  ///< accepted (not unknown)
  std::string label;      ///< the answer's label when answered
  CrowdOutcome outcome;
  bool correct = false;
  double confidence = -1;  ///< the answer's, when answered and stated ([0, 1]; -1 = none)
  bool route = false;      ///< answered as a route
};

struct Tally {
  int n = 0, correct = 0;
  double rate() const { return n ? static_cast<double>(correct) / n : 0.0; }
};

struct RealHandsReport {
  std::string recogniser;
  std::vector<RealHandsResult> results;
  /// zoom -> tallies. "command" = move, expand, contract, rotate_cw, rotate_ccw together.
  std::map<double, Tally> command, none, robustness;
  std::map<double, std::map<std::string, Tally>> per_intent;  ///< zoom -> intent -> tally
  std::map<double, std::map<std::string, Tally>> per_device;  ///< zoom -> "folder/device"
  std::map<std::string, Tally> per_folder;                    ///< all zooms
  /// Answered command and none gestures, all zooms, by what the player is told:
  /// confidence_words() of the answer's confidence ("sure", "likely", "not sure"), or "route".
  /// correct = the outcome was what the hand meant. Empty if the recogniser states none.
  std::map<std::string, Tally> per_confidence;
  std::map<std::string, double> confidence_sum;  ///< summed confidence per key (mean = / n)
  int errors = 0;
  /// MMG symbol strokes (not commands): files, answered unknown, errors.
  int mmg_files = 0, mmg_rejected = 0, mmg_errors = 0;
  double mmg_rejection() const {
    const int n = mmg_files - mmg_errors;
    return n > 0 ? static_cast<double>(mmg_rejected) / n : 0.0;
  }
};

/// Progress callback: (done, total).
using RealHandsProgress = std::function<void(int, int)>;

/// Runs every non-excluded case of `cases` (files relative to `dir`) at every zoom through
/// `answer`, and, if `mmg_dir` is not empty, every .json file under it (MMG symbol strokes,
/// load_any_recording) to count how many are rejected as unknown.
Status evaluate_real_hands(const std::string& dir, const std::vector<RealHandsCase>& cases,
                           const std::string& mmg_dir, const RealHandsAnswerer& answer,
                           const RealHandsParams& p, RealHandsReport* out,
                           const RealHandsProgress& progress = nullptr);

/// The device a result is reported under: "<folder>/<device name>" with the `N:` name of the
/// file (without the gesture and source file a converted log appends: "Flutter phone drag
/// phone_12.csv" -> "Flutter phone"), or, for a file without one, its file name up to the
/// first '.' (else up to the last '_': "Wacom_Bamboo_16FG_4x5_Finger_double-tap").
std::string real_hands_device(const std::string& relative_file, const std::string& device_name);

/// Examples of a database for training the baseline recognisers (`db eval`'s examples: every
/// recording with a clip, with its clip's stored motion, fitted now if missing). `motions`
/// owns the motions the examples point at; `skipped` (if given) counts the recordings without
/// a clip (play sessions), which are left out.
Status load_eval_examples(const Database& db, std::vector<EvalExample>* out,
                          std::map<std::int64_t, sim::CrowdMotion>* motions,
                          int* skipped = nullptr);

}  // namespace control
