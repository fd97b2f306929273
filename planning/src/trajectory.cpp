// Scaffolding; replaced as the trajectory timing lands.
namespace dexpbd::planning {}
