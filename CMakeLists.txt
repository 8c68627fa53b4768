cmake_minimum_required(VERSION 3.25)
project(qservo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# bin/, share/qservo, share/doc/qservo, lib/systemd/system under the install prefix.
include(GNUInstallDirs)
# The three programs land in one folder of the build (build/<preset>/bin/), as they are installed.
set(QSERVO_BIN_DIR ${PROJECT_BINARY_DIR}/bin)

option(QSERVO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QSERVO_BUILD_TESTS "Build the test suite" ON)
option(QSERVO_BUILD_BENCHMARKS "Build the benchmark executable (needs Google Benchmark and glm)" OFF)
# Warnings are errors in the presets and in CI, where the compiler is known; a user's or a
# packager's plain build keeps them warnings (a newer compiler's new warning must not break it).
option(QSERVO_WERROR "Treat warnings on project code as errors" OFF)
option(QSERVO_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang; the whole build gets ASan+UBSan)" OFF)
# qservod --dds (ROS 2 topics over Cyclone DDS). On by default like every other dependency, so a
# build without the packages stops at configure instead of passing without the feature; a
# packager without Cyclone passes -DQSERVO_DDS=OFF, and `qservod --dds` then says so (exit 2).
option(QSERVO_DDS "qservod --dds: ROS 2 topics over Cyclone DDS (cyclonedds-dev, cyclonedds-tools)" ON)

# Every dependency is a Debian 12 package; nothing is fetched at configure or build time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(QSERVO_DDS)
  # Cyclone's idlc generates C, so the project gains a C compiler with the feature.
  enable_language(C)
  find_package(CycloneDDS 0.10 REQUIRED CONFIG)
endif()

if(QSERVO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QSERVO_FUZZ needs clang (libFuzzer): use the fuzz preset (clang++-14)")
  endif()
  # Coverage for libFuzzer in every object; the fuzz executables link libFuzzer itself.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
elseif(QSERVO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Strict warnings on project code only (third-party headers come in as SYSTEM includes).
function(qservo_strict target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Woverloaded-virtual -Wdouble-promotion)
  if(QSERVO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(QSERVO_SANITIZE)
    # g++ 12 reports false maybe-uninitialized warnings inside libstdc++ (<regex>, std::function)
    # once ASan instrumentation is optimised; the plain build keeps the warning.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(sim)
add_subdirectory(firmware_host)
# What is installed besides the programs (the unit, the examples, the docs), and the package.
add_subdirectory(config)

if(QSERVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Fuzz targets (QSERVO_FUZZ) and, with the tests, the replay of their corpus.
add_subdirectory(fuzz)

# `cpack -G DEB` in the build folder: qservo_<version>_<arch>.deb with the layout `cmake --install`
# makes under /usr, its library dependencies found by dpkg-shlibdeps (dpkg-dev), and a postinst
# that creates the service's user and group (config/debian/postinst).
set(CPACK_PACKAGE_NAME qservo)
set(CPACK_PACKAGE_VENDOR "the qservo project")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "orientation servo controller for camera gimbals, pan-tilt heads and robotic wrists")
set(CPACK_PACKAGE_DESCRIPTION "qservo plays timed keyframe orientations (Squad, Slerp, Spring, a C2 spline) \
on camera gimbals, pan-tilt heads and robotic wrists within their joint limits, over Modbus TCP/RTU \
(its generic map or CiA 402 drives), SimpleBGC, MAVLink gimbal v2 and Pelco-D. It ships the daemon \
qservod with its control socket, the qservo command line and the qservo-sim simulated devices.")
set(CPACK_PACKAGE_CONTACT "qservo maintainers <maintainers@qservo.invalid>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
# The install scripts then see CMAKE_INSTALL_PREFIX = CPACK_INSTALL_PREFIX = /usr, whatever the build was
# configured with (config/CMakeLists.txt writes the unit with it).
set(CPACK_SET_DESTDIR ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The programs without their symbol tables (a RelWithDebInfo tree would otherwise ship 250 MB).
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/config/debian/postinst)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
