// butepage.h - loader for the two-person skeleton text format of Butepage et al. (2020).
//
// Layout of a data set directory:
//   annotation.txt                     `class pair rec start stop leader` per line
//   <class folder>/pair_P_rec_R_user_U.txt   U = 1, 2; class folders waving, shaking, rocket,
//                                      parachute (letters w, s, r, p in the annotation)
// A person file has a line per frame: `dt 8 x1 y1 z1 ... x8 y8 z8` (dt seconds, positions in
// millimetres, camera frame with +Y up). The loader converts to metres.
//
// Bad input: a line with too few fields (a truncated line, typically the last one) is skipped
// with a warning and counted; different frame counts for the two people are truncated to the
// shorter with a warning; NaN/inf, non-numbers, a joint count other than 8, extra fields, or a
// missing person file are errors naming the file and line.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "mocap/interaction.h"

namespace mocap::interaction {

/// One person's frames as read from a Butepage file.
struct ButepagePerson {
  std::vector<Pose> poses;  ///< metres
  std::vector<double> dt;   ///< seconds, per frame as written
  int skipped_lines = 0;  ///< a cut last line skipped (0 or 1; a short line elsewhere is an error)
};

/// Parses one person file's text; `name` is used in messages. Warnings are appended.
sim::Status parse_butepage_person(std::string_view text, const std::string& name,
                                  ButepagePerson* out, std::vector<std::string>* warnings);

/// Loads `user1` and `user2` (the two files of one recording) into a pair motion (A = user 1).
/// fps is 1 / median(dt).
sim::Status load_butepage_recording(const std::string& user1, const std::string& user2,
                                    PairMotion* out, std::vector<std::string>* warnings);

/// One line of annotation.txt.
struct ButepageAnnotation {
  char cls = '?';          ///< w, s, r, p
  std::string class_name;  ///< waving, shaking, rocket, parachute
  int pair = 0, rec = 0;
  int start = 0, stop = 0;  ///< frame range [start, stop] (inclusive), raw file frames
  int leader = 0;           ///< 0: user 1 leads, 1: user 2 leads (as annotated)
  int line = 0;             ///< line in annotation.txt
};

/// Parses annotation text. Blank lines and lines starting with '#' are ignored.
sim::Status parse_butepage_annotations(std::string_view text, const std::string& name,
                                       std::vector<ButepageAnnotation>* out);

/// Class folder name for an annotation letter ("waving" for 'w'); empty if unknown.
std::string butepage_class_name(char cls);

/// An annotated segment of a recording: the pair motion cut to [start, stop].
struct ButepageSegment {
  ButepageAnnotation ann;
  PairMotion motion;
  std::string id;  ///< e.g. "shaking/pair_1_rec_0"
};

/// Loads every annotated segment of a data set directory. Recordings are read once each.
/// A stop beyond the recording is clamped with a warning; an empty range is an error.
sim::Status load_butepage_dataset(const std::string& dir, std::vector<ButepageSegment>* out,
                                  std::vector<std::string>* warnings);

}  // namespace mocap::interaction
