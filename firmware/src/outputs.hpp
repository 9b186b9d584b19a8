// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one check every `booth` command makes of the files it is about to write, before any work:
// an output must not be one of the command's inputs or another of its outputs, must not be
// something other than a regular file where it exists already (a folder, a device node, a FIFO, a
// symbolic link), must sit in a folder that exists and that the command may write in, and must
// carry one of the extensions its command writes.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>
#include "booth/config/errors.hpp"
#include "booth/core/attributes.hpp"

namespace booth::firmware {

// A refused output: "<flag> <path>: <reason>". main() maps it, as every bad input, to exit 3.
class OutputError : public booth::InputError {
 public:
  using booth::InputError::InputError;
};

struct OutputFile {
  std::string flag;                     // how the user named it: "OUT", "--report"
  std::filesystem::path path;           // empty: not asked for, not checked
  std::vector<std::string> extensions;  // accepted, lower case with the dot; empty: any
};

// The extensions of the mesh writers (core::write_mesh), of JSON reports and of TOML files.
std::vector<std::string> mesh_extensions();
inline const std::vector<std::string> kJsonExtension{".json"};
inline const std::vector<std::string> kTomlExtension{".toml"};

// Throws OutputError for the first output that breaks a rule above. `inputs` are the files the
// command reads (empty paths ignored); an output is "the same" as one when both name the same
// file (std::filesystem::equivalent) or the same absolute path.
void check_outputs(const std::vector<std::filesystem::path>& inputs,
                   const std::vector<OutputFile>& outputs);

// A folder the command writes its files into (`booth lod`'s OUTDIR, `booth crowd --out`):
// refused, as "<flag> <folder>: <reason>", when it is empty, a link to nothing, exists and is not
// a folder, when the nearest folder of its path that exists is not one or cannot be written in,
// or when one of `inputs` (empty paths ignored) is the folder or lies inside it.
void check_output_folder(const std::vector<std::filesystem::path>& inputs, const std::string& flag,
                         const std::filesystem::path& folder);

// Throws OutputError, "<flag> <path>: lies inside <what> <folder>, <why>", for the first of
// `outputs` that lies inside `folder`: a set the command reads ("SET", "which the command
// reads"), or one it writes whole ("OUTDIR", "where the set's own files go").
void check_outside(const std::filesystem::path& folder, const std::string& what,
                   const std::string& why, const std::vector<OutputFile>& outputs);

// Warns (as `tool`) when `source` carried a skin or colours that `kept` says `output` does not
// hold (it is not a PLY).
void warn_unkept(const char* tool, const std::filesystem::path& output,
                 const core::AttributedMesh& source, core::KeptAttributes kept);

}  // namespace booth::firmware
