find_package(Boost 1.74 REQUIRED)

add_library(lfd_server
  src/app.cpp
  src/http.cpp
)
target_include_directories(lfd_server PUBLIC include)
target_link_libraries(lfd_server PUBLIC lfd_sim Boost::headers Threads::Threads)

add_executable(lfd-server src/main.cpp)
target_link_libraries(lfd-server PRIVATE lfd_server)
