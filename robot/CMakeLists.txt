# robot/: one responsibility per folder and target (docs/architecture.md). The navigator, the HAL
# and the real-hardware backends (B12, video) use fbn_nav only; what touches the simulator (its
# backend, the B12 emulator, the evaluation against ground truth) links fbn_sim.
find_package(Threads REQUIRED)

# One static library per folder, from every .cc in it.
function(fbn_robot_library name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cc)
  list(FILTER sources EXCLUDE REGEX ".*/fbn_main\\.cc$")
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

add_library(fbn_common INTERFACE)  # the exit codes and InputError; whole numbers from text
target_include_directories(fbn_common INTERFACE ${PROJECT_SOURCE_DIR})

fbn_robot_library(fbn_output output)  # outputs staged, checked, locked, cleaned on any exit
target_link_libraries(fbn_output PUBLIC fbn_common)

fbn_robot_library(fbn_hal hal)  # the Camera and Robot interfaces, motion scripts through them
target_link_libraries(fbn_hal PUBLIC fbn_nav)

fbn_robot_library(fbn_b12 b12)  # the RWI B12 over serial: protocol, driver, calibration
target_link_libraries(fbn_b12 PUBLIC fbn_hal PRIVATE yaml-cpp Threads::Threads)

fbn_robot_library(fbn_video video)  # V4L2 devices and video files as a Camera
target_link_libraries(fbn_video PUBLIC fbn_hal PRIVATE opencv_videoio)

# The camera and robot links over ZeroMQ + Protocol Buffers: clients, servers, the status stream.
# The messages are generated from remote/fbn_link.proto into the build tree; the generated code
# is compiled without warnings (it is not ours) and its headers are included as system headers.
fbn_robot_library(fbn_remote remote)
set(fbn_link_out ${CMAKE_CURRENT_BINARY_DIR}/generated)
protobuf_generate(TARGET fbn_remote LANGUAGE cpp OUT_VAR fbn_link_generated
                  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/remote/fbn_link.proto
                  PROTOC_OUT_DIR ${fbn_link_out}/robot)
set_source_files_properties(${fbn_link_generated} PROPERTIES COMPILE_OPTIONS "-w")
# "robot/remote/fbn_link.pb.h" for us and raw peers in tests; "remote/fbn_link.pb.h" for protoc's
# own .pb.cc.
target_include_directories(fbn_remote SYSTEM PUBLIC ${fbn_link_out} PRIVATE ${fbn_link_out}/robot)
target_link_libraries(fbn_remote PUBLIC fbn_hal protobuf::libprotobuf cppzmq PRIVATE
                      Threads::Threads)

fbn_robot_library(fbn_navigator navigator)  # the FBN cycle over the HAL
target_link_libraries(fbn_navigator PUBLIC fbn_hal fbn_nav nlohmann_json::nlohmann_json PRIVATE yaml-cpp)

fbn_robot_library(fbn_session session)  # what a navigation run records without ground truth
target_link_libraries(fbn_session PUBLIC fbn_navigator fbn_output nlohmann_json::nlohmann_json)

fbn_robot_library(fbn_sim_backend sim_backend)  # the simulator behind the HAL
target_link_libraries(fbn_sim_backend PUBLIC fbn_hal fbn_sim)

fbn_robot_library(fbn_b12_emulator b12_emulator)  # a simulated B12 on a pseudo-terminal
target_link_libraries(fbn_b12_emulator PUBLIC fbn_b12 fbn_sim PRIVATE util Threads::Threads)

fbn_robot_library(fbn_eval eval)  # fbn run and fbn suite: the navigator measured against truth
target_link_libraries(fbn_eval PUBLIC fbn_session fbn_sim_backend fbn_common)

fbn_robot_library(fbn_cli cli)  # the fbn commands
target_link_libraries(fbn_cli PUBLIC fbn_eval fbn_session fbn_b12 fbn_b12_emulator fbn_video fbn_remote
                      CLI11::CLI11)
# fbn suite's default scene list: every scene of the source tree.
target_compile_definitions(fbn_cli PRIVATE FBN_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")

add_executable(fbn cli/fbn_main.cc)
target_link_libraries(fbn PRIVATE fbn_cli)
