# Makes the modified copies of dbc/*.dbc that tests/can_frames_from_dbc builds a node from:
#   cmake -DSOURCE_DIR=<dbc dir> -DOUT_DIR=<dir> -P modify_dbc.cmake
# Each change is one a user could make in the DBC; the test checks the node follows it.
function(modify in)
  file(READ ${SOURCE_DIR}/${in} text)
  set(i 0)
  list(LENGTH ARGN n)
  while(i LESS n)
    list(GET ARGN ${i} from)
    math(EXPR j "${i} + 1")
    list(GET ARGN ${j} to)
    string(FIND "${text}" "${from}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "modify_dbc: '${from}' not in ${in}: the test's modifications need updating")
    endif()
    string(REPLACE "${from}" "${to}" text "${text}")
    math(EXPR i "${i} + 2")
  endwhile()
  file(WRITE ${OUT_DIR}/${in} "${text}")
endfunction()

file(MAKE_DIRECTORY ${OUT_DIR})
# CAN-FIX: pitch moves from 384 to 400 (frame ID) at 0.02 deg (factor); roll gets an offset of
# 10 deg; heading shrinks to 12 bits (length).
modify(strapdown-canfix.dbc
  "BO_ 384 PitchAngle" "BO_ 400 PitchAngle"
  " SG_ 384 " " SG_ 400 "
  " BO_ 384 " " BO_ 400 "
  "PitchAngle : 24|16@1- (0.01,0)" "PitchAngle : 24|16@1- (0.02,0)"
  "RollAngle : 24|16@1- (0.01,0)" "RollAngle : 24|16@1- (0.01,10)"
  "Heading : 24|16@1+ (0.1,0)" "Heading : 24|12@1+ (0.1,0)")
# CANaerospace: pitch moves from 311 to 313; the GPS latitude's LONG type is read at 1e-6 deg;
# UTC is taken from 1201 instead of 1200.
modify(strapdown-canaerospace.dbc
  "BO_ 311 BodyPitchAngle" "BO_ 313 BodyPitchAngle"
  " SG_ 311 " " SG_ 313 "
  " BO_ 311 " " BO_ 313 "
  "VAL_ 311 " "VAL_ 313 "
  "SIG_VALTYPE_ 311 " "SIG_VALTYPE_ 313 "
  "LatitudeLong m3 : 39|32@0- (1e-07,0)" "LatitudeLong m3 : 39|32@0- (1e-06,0)"
  "BO_ 1200 Utc" "BO_ 1201 Utc"
  "CM_ BO_ 1200 " "CM_ BO_ 1201 "
  "VAL_ 1200 " "VAL_ 1201 ")
