// dexpbd_simulation: scaffolding; replaced by the library's sources as they land.
namespace dexpbd::simulation {}
