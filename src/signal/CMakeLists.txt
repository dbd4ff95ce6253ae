# Signals: exponential sweeps, deconvolution (Farina), Welch H1 transfer
# functions, WAV input. FFTW for transforms, libsndfile for audio files.
find_path(FFTW3_INCLUDE_DIR fftw3.h REQUIRED)
find_library(FFTW3_LIBRARY fftw3 REQUIRED)
find_path(SNDFILE_INCLUDE_DIR sndfile.h REQUIRED)
find_library(SNDFILE_LIBRARY sndfile REQUIRED)
file(GLOB SIGNAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(signal
  SOURCES ${SIGNAL_SOURCES}
  PUBLIC_DEPS metrobot_core
  PRIVATE_DEPS fmt::fmt ${FFTW3_LIBRARY} ${SNDFILE_LIBRARY})
target_include_directories(metrobot_signal PRIVATE ${FFTW3_INCLUDE_DIR} ${SNDFILE_INCLUDE_DIR})
