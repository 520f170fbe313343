# The HAL, its backends and the fbn program. Uses fbn_nav and fbn_sim; OpenCV videoio for the
# real camera (robot/video_camera.h).
find_package(Threads REQUIRED)
file(GLOB FBN_ROBOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER FBN_ROBOT_SOURCES EXCLUDE REGEX ".*/fbn_main\\.cc$")
add_library(fbn_robot STATIC ${FBN_ROBOT_SOURCES})
target_include_directories(fbn_robot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fbn_robot PUBLIC fbn_nav fbn_sim CLI11::CLI11 spdlog::spdlog util
                      nlohmann_json::nlohmann_json Threads::Threads opencv_videoio)
# fbn suite's default scene list: every scene of the source tree.
target_compile_definitions(fbn_robot PRIVATE FBN_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")

add_executable(fbn fbn_main.cc)
target_link_libraries(fbn PRIVATE fbn_robot)
