# Copies what uampc reads at run time into SHARE_DIR (BINARY_DIR/share/uampc), the data
# directory a build tree's executables find next to themselves and the tree that is
# installed as PREFIX/share/uampc. FILES: paths relative to SOURCE_DIR/data, separated by
# '|'. CONFIGS: paths relative to SOURCE_DIR/configs; in SHARE_DIR/configs their
# "../data/" becomes "../", since the data lies directly above them there.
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
  string(REPLACE "../data/" "../" text "${text}")
  file(WRITE ${SHARE_DIR}/configs/${f} "${text}")
endforeach()
