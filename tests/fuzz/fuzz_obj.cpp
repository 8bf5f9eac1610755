// libFuzzer target: bytes as Wavefront OBJ (engine/io/obj.h), the text a job's `mesh.obj`
// carries. read_obj() either returns a mesh or throws InvalidInputError naming the line; a
// mesh it returns then goes through build_topology(), as parse_job does with it, which may
// refuse it with InvalidInputError too. Any other exception, or a sanitizer report, is a bug.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/core/errors.h"
#include "engine/io/obj.h"
#include "engine/mesh/build_topology.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const subflow::ControlMesh mesh = subflow::read_obj(text);
    (void)subflow::build_topology(mesh);
  } catch (const subflow::InvalidInputError&) {
    // Refused input, with a pointer and a reason: the expected outcome for most bytes.
  }
  return 0;
}
