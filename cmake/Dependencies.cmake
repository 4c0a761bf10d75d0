# Every external library is a Debian 12 package (the ./siloflow script installs them).
# PETSc ships only pkg-config; HDF5 must be the OpenMPI build that PETSc links, never the serial one.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc>=3.18)
pkg_check_modules(HDF5_MPI REQUIRED IMPORTED_TARGET hdf5-openmpi)
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(SUNDIALS 6.4 REQUIRED CONFIG)
find_package(GSL REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(tomlplusplus 3 REQUIRED CONFIG)
find_package(CLI11 2 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(Threads REQUIRED)
