# Every dependency is a Debian 12 package (scripts/deps.sh installs them); nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs video videoio)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
# The links between the camera server, the robot server and the navigator (robot/remote/):
# Protocol Buffers (FindProtobuf: protobuf::libprotobuf, protoc, protobuf_generate) and ZeroMQ
# through cppzmq (its config finds libzmq with pkg-config).
find_package(Protobuf 3.12 REQUIRED)
find_package(cppzmq 4.7 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# Bullet's Debian config has no version file and gives paths relative to BULLET_ROOT_DIR; its
# library list names BulletInverseDynamics, which lives in another package. We use the double
# precision build and resolve each library we need ourselves.
find_package(Bullet REQUIRED CONFIG NAMES Bullet bullet CONFIGS BulletConfig-float64.cmake)
if(BULLET_VERSION_STRING VERSION_LESS 3.0)
  message(FATAL_ERROR "Bullet >= 3.0 needed, found ${BULLET_VERSION_STRING}")
endif()
add_library(fbn_bullet INTERFACE)
target_include_directories(fbn_bullet SYSTEM INTERFACE "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
target_compile_definitions(fbn_bullet INTERFACE BT_USE_DOUBLE_PRECISION)
foreach(lib BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)
  find_library(FBN_LIB_${lib} NAMES ${lib} PATHS "${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS}" REQUIRED)
  target_link_libraries(fbn_bullet INTERFACE "${FBN_LIB_${lib}}")
endforeach()
message(STATUS "Bullet ${BULLET_VERSION_STRING} (double precision)")

if(BUILD_TESTING OR NOT DEFINED BUILD_TESTING)
  find_package(GTest REQUIRED)
  if(FBN_BUILD_BENCHMARKS)
    find_package(benchmark REQUIRED)
  endif()
endif()
