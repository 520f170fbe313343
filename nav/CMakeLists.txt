# The navigation core: Eigen and OpenCV only (no Bullet, no GL, no module of ours).
file(GLOB FBN_NAV_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(fbn_nav STATIC ${FBN_NAV_SOURCES})
target_include_directories(fbn_nav PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fbn_nav PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs opencv_video)
