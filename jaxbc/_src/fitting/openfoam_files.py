"""The files of `export --openfoam DIR`, relative to `DIR`: the standard library only, so that
the command line checks every planned output before importing JAX."""

OPENFOAM_FILES = (
    "jaxbc_wall.c",
    "jaxbcSpecularity.H",
    "jaxbcParticleSlip/jaxbcParticleSlipFvPatchVectorField.H",
    "jaxbcParticleSlip/jaxbcParticleSlipFvPatchVectorField.C",
    "jaxbcParticleTheta/jaxbcParticleThetaFvPatchScalarField.H",
    "jaxbcParticleTheta/jaxbcParticleThetaFvPatchScalarField.C",
    "Make/files",
    "Make/options",
    "build.sh",
    "README.md",
)
