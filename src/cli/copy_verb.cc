// skelpipe copy IN OUT: read and write, the identity pipeline (.gltf <-> .glb).
#include <filesystem>
#include <iostream>

#include "cli/common.h"
#include "cli/verbs.h"
#include "skelpipe/io/gltf_writer.h"

namespace skelpipe::cli {

VerbRun add_copy_verb(CLI::App& app) {
  struct Args {
    std::string in, out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "copy", "Read a glTF file and write it back (.gltf or .glb, by OUT's extension)");
  cmd->add_option("IN", args->in, "input .gltf or .glb")->required();
  cmd->add_option("OUT", args->out, "output .gltf (+ .bin beside it) or .glb")->required();
  cmd->footer(
      "Everything skelpipe does not model (meshes, materials, images, extensions, "
      "KHR_animation_pointer channels) is kept; buffers are merged into one, data: URIs move into "
      "the GLB binary chunk; a .gltf gets OUT_STEM.bin and copies of its external images "
      "(OUT_STEM.imageN.EXT) beside it. The files are written to temporary files and renamed into "
      "place together. Refused (exit 2, nothing written): any of them replacing IN or a file IN refers "
      "to, or an existing OUT_STEM.bin or image copy that is not part of a previous OUT.\n\n"
      "Example:\n  skelpipe copy fixtures/two_bone_arm.gltf out/two_bone_arm.glb");
  return [args] {
    int exit_code = kExitOk;
    auto asset = load_input(args->in, args->out, exit_code);
    if (!asset) return exit_code;
    auto written = io::write_gltf(*asset, args->out);
    if (!written) {
      print_error(written.error());
      return kExitDataError;
    }
    for (const std::string& w : written->warnings) std::cerr << "warning: " << args->out << ": " << w << "\n";
    std::cout << "wrote " << args->out << " (" << written->bytes << " bytes)\n";
    return kExitOk;
  };
}

}  // namespace skelpipe::cli
