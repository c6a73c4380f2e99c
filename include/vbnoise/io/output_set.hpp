// The outputs of one run, replaced together: all of them, or none when one fails.
#pragma once

#include <filesystem>
#include <functional>
#include <vector>

namespace vbnoise::io {

/// Outputs written one by one and renamed over their targets together, once all are written.
/// write() writes each whole to a fresh temporary beside its target; commit() renames them, in
/// the order written. Until commit(), and when any write fails, every target keeps what it held
/// before the run (the destructor removes the temporaries), so that an output file and the
/// --json or --fits of another run are never found side by side. As with
/// write_file_atomically, a symbolic link is written through and a device or FIFO is written in
/// place, at once (it cannot be replaced later).
class OutputSet {
 public:
  OutputSet() = default;
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  /// The path to write the output `target` to: a fresh temporary beside it (beside the file a
  /// symbolic link names), renamed by commit(), or `target` itself for a device or FIFO.
  std::filesystem::path stage(const std::filesystem::path& target);

  /// Calls `write(stage(target))`. An IoError of `write` that names the temporary is thrown
  /// again naming `target`.
  void write(const std::filesystem::path& target,
             const std::function<void(const std::filesystem::path&)>& write);

  /// Renames every temporary over its target. First checks that each target can be replaced
  /// (not immutable, not another user's file in a sticky folder): otherwise IoError naming it,
  /// and none is replaced. Throws IoError naming a target whose rename still failed (a race:
  /// those before it are then replaced already).
  void commit();

 private:
  struct Staged {
    std::filesystem::path target;    // as the caller named it (in the errors)
    std::filesystem::path replaced;  // the file renamed over: a symbolic link's target
    std::filesystem::path temp;      // written, not yet renamed
  };
  std::vector<Staged> staged_;
};

}  // namespace vbnoise::io
