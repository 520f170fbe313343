# The simulator: Bullet world, B12 model, OSMesa camera, scenes, ground truth. Never uses robot/
file(GLOB FBN_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(fbn_sim STATIC ${FBN_SIM_SOURCES})
target_include_directories(fbn_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(fbn_sim PRIVATE GL_GLEXT_PROTOTYPES)
# Link OSMesa only, never OpenGL::GL / -lGL (docs: debian-notes, GLVND dispatch renders nothing).
target_link_libraries(fbn_sim PUBLIC fbn_nav yaml-cpp nlohmann_json::nlohmann_json
                      PRIVATE fbn_bullet PkgConfig::OSMESA)
