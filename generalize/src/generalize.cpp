// dexpbd_generalize: scaffolding; replaced by the library's sources as they land.
namespace dexpbd::generalize {}
