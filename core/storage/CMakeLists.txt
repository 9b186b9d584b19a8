# SPDX-License-Identifier: Apache-2.0
# storage: where the booth's files meet the file system (include/booth/storage/): atomic files
# and their temporaries (file_io), folders opened beneath a mount (safe_dir), SHA-256 (sha256,
# through OpenSSL's libcrypto, the only file that includes it), owned descriptors (unique_fd).
# Below core: it depends on config's names and errors only.
add_library(booth_storage
  src/file_io.cpp
  src/safe_dir.cpp
  src/sha256.cpp
)
add_library(booth::storage ALIAS booth_storage)
target_include_directories(booth_storage PUBLIC include)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
target_link_libraries(booth_storage
  PUBLIC booth::config
  PRIVATE booth_warnings OpenSSL::Crypto)
