# device: one adapter per piece of hardware, each behind a small interface with a twin.
# Nothing here yet: the capture and appliance issues bring the camera, GPIO and storage adapters.
add_library(booth_device INTERFACE)
add_library(booth::device ALIAS booth_device)
target_link_libraries(booth_device INTERFACE booth::config booth::core)
