# The format library: no GL, no Embree.
add_library(q3bsp STATIC
  bsp.cpp
  bsp_tree.cpp
  entities.cpp
  map_file.cpp
  srf.cpp
  shader_script.cpp
  filesystem.cpp
  image.cpp
  text.cpp
  lexer.cpp
)
target_link_libraries(q3bsp PUBLIC glm::glm PRIVATE PkgConfig::LIBZIP PkgConfig::STB)
