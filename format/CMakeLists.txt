# The .prts format and its loader. For now only the shared error type lives here; it depends on
# nothing so that every other module can use it.
add_library(prts_status INTERFACE)
target_include_directories(prts_status INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
