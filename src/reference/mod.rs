//! References computed in the project: bubble ODEs (RP, KM, Gilmore) and a 1-D spherical compressible solver.
