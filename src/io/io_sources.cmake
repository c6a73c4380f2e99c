# Sources of the I/O stage (readers and writers), added to the vbnoise library.
set(VBNOISE_IO_SOURCES
  src/io/point_io.cpp
  src/io/atomic_file.cpp
  src/io/output_set.cpp
  src/io/temporaries.cpp
  src/io/io_common.cpp
  src/io/ply.cpp
  src/io/ply_writer.cpp
  src/io/text.cpp
  src/io/text_fields.cpp
  src/io/off.cpp
  src/io/las.cpp
  src/io/las_format.cpp
  src/io/las_writer.cpp
  src/io/pcd.cpp
  src/io/point_stream.cpp
)
