// joints3d.csv: the 15-joint table shared by ground truth and tracking
// output (core/joints.h; docs/FORMATS.md, "joints3d.csv").
//
//   frame,pelvis_x,pelvis_y,pelvis_z,neck_x,...,r_ankle_z
//   0,0.0123,-0.4,0.95,...
//   1,,,,...                      <- no estimate for frame 1: 45 empty fields
//
// One header line, then one row per frame: the frame number (an integer >= 0,
// strictly increasing down the file) and 45 coordinates in metres, world
// frame (z up), joints in core/joints.h order. A row has either all 45
// values or none. Numbers are written as the shortest decimal that reads back
// to the same double (exact round trip). Lines end with "\n"; "\r\n" is read
// too; a final empty line is allowed.
#pragma once

#include <filesystem>
#include <string>

#include "skelcap/core/joints.h"
#include "skelcap/io/atomic_file.h"

namespace skelcap {

// The header line, without the line end.
std::string JointTableHeader();

// Reads a joints3d.csv. Throws skelcap::Error naming the file and the line
// (1-based) for a wrong header, a wrong field count, a value that is not a
// finite number, a partly empty row, or a frame number that is negative or
// not increasing.
JointTable ReadJointTable(const std::filesystem::path& file);

// Writes `table` atomically (io/atomic_file.h). Throws skelcap::Error naming
// the file for non-finite coordinates, negative or non-increasing frames.
void WriteJointTable(const std::filesystem::path& file, const JointTable& table);

// The same file written row by row (constant memory): the header at
// construction, Add() per row, Commit() renames it into place (atomic; not
// committed, nothing is written). WriteJointTable is this writer over the
// table's rows, so both give the same bytes. Add() throws like
// WriteJointTable for a bad row.
class JointTableWriter {
 public:
  explicit JointTableWriter(const std::filesystem::path& file);
  void Add(const JointTable::Row& row);
  void Commit() { out_.Commit(); }
  int rows() const { return rows_; }

 private:
  std::filesystem::path file_;
  AtomicFileWriter out_;
  std::string line_;
  int rows_ = 0;
  int last_frame_ = -1;
};

}  // namespace skelcap
