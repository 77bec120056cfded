# The page of cats serve (web/) and uPlot (web/node_modules, from `npm ci` in scripts/setup.sh)
# as string literals in a generated source, regenerated when one of them changes: cats-serve
# reads no file to serve its page, and nothing is fetched at run time.
# Sets CATS_WEB_ASSETS_CPP, or leaves it empty (with a warning) when uPlot is not installed.
set(CATS_WEB_DIR ${PROJECT_SOURCE_DIR}/web)
set(CATS_WEB_FILES
  "/|index.html|text/html"
  "/app.js|app.js|text/javascript"
  "/style.css|style.css|text/css"
  "/uPlot.iife.min.js|node_modules/uplot/dist/uPlot.iife.min.js|text/javascript"
  "/uPlot.min.css|node_modules/uplot/dist/uPlot.min.css|text/css")
set(CATS_WEB_ASSETS_CPP "")
if(NOT EXISTS ${CATS_WEB_DIR}/node_modules/uplot/dist/uPlot.iife.min.js)
  message(WARNING "cats: web/node_modules/uplot is missing (scripts/setup.sh runs npm ci in web/): cats-serve is not built")
  return()
endif()
include(${PROJECT_SOURCE_DIR}/cmake/text_table.cmake)
set(entries "")
foreach(item ${CATS_WEB_FILES})
  string(REPLACE "|" ";" parts "${item}")
  list(GET parts 0 url)
  list(GET parts 1 file)
  list(GET parts 2 type)
  cats_raw_string(literal ${CATS_WEB_DIR}/${file} cats_web)
  string(APPEND entries "    {\"${url}\", \"${type}; charset=utf-8\", ${literal}},\n")
endforeach()
cats_text_table(${PROJECT_BINARY_DIR}/web_assets.cpp serve/web_assets.hpp cats::serve WebAsset web_assets "${entries}")
set(CATS_WEB_ASSETS_CPP ${PROJECT_BINARY_DIR}/web_assets.cpp)
# Each file is one literal; one beyond the 65,536 characters C++ compilers must support (uPlot's
# script is 50 kB today) is taken by GCC and clang, whose -Wpedantic would say so.
set_source_files_properties(${CATS_WEB_ASSETS_CPP} PROPERTIES COMPILE_OPTIONS "-Wno-overlength-strings")
