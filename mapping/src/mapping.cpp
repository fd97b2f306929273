// dexpbd_mapping: scaffolding; replaced by the library's sources as they land.
namespace dexpbd::mapping {}
