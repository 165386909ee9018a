# The Debian packages fdof's libraries link, for the main build and the fuzz build alike.
find_package(embree 3 CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(OpenEXR 3 CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
set(FDOF_PACKAGE_TARGETS embree TBB::tbb OpenEXR::OpenEXR glm::glm TinyGLTF::TinyGLTF
    tinyobjloader::tinyobjloader nlohmann_json::nlohmann_json PkgConfig::STB)
