# Copies what uampc reads at run time into SHARE_DIR (BINARY_DIR/share/uampc), the data
# directory a build tree's executables find next to themselves and the tree that is
# installed as PREFIX/share/uampc. FILES: paths relative to SOURCE_DIR/data, separated by
# '|'. CONFIGS: paths relative to SOURCE_DIR/configs (configs/readings/ included); in
# SHARE_DIR/configs their "../data/" becomes "../", since the data lies one level closer
# there, and their output.directory is left out (see below).
string(REPLACE "|" ";" FILES "${FILES}")
string(REPLACE "|" ";" CONFIGS "${CONFIGS}")
foreach(f IN LISTS FILES)
  get_filename_component(dir ${SHARE_DIR}/${f} DIRECTORY)
  file(MAKE_DIRECTORY ${dir})
  file(COPY_FILE ${SOURCE_DIR}/data/${f} ${SHARE_DIR}/${f})
endforeach()
file(MAKE_DIRECTORY ${SHARE_DIR}/configs)
foreach(f IN LISTS CONFIGS)
  file(READ ${SOURCE_DIR}/configs/${f} text)
  # The data lies above the copies by one level less: ../data/ -> ../, ../../data/ -> ../../.
  string(REPLACE "../data/" "../" text "${text}")
  # Their output.directory (../out/NAME, beside the source tree) would lie inside the data
  # directory, in an install tree; left out, a run writes to the default out/NAME in the
  # current directory.
  string(REGEX REPLACE "\n( *)directory: (\\.\\./)+out/[^\n]*"
         "\n\\1# directory: left out of this copy; the default is out/<file name> in the current directory"
         text "${text}")
  get_filename_component(dir ${SHARE_DIR}/configs/${f} DIRECTORY)
  file(MAKE_DIRECTORY ${dir})
  file(WRITE ${SHARE_DIR}/configs/${f} "${text}")
endforeach()
