${banner}
#ifndef jaxbcSpecularity_H
#define jaxbcSpecularity_H

#include "fvPatchFields.H"
#include "Switch.H"

// the wall model (jaxbc_wall.c, compiled as C with hidden visibility)
extern "C" double jaxbc_phip(double uslip, double g_theta);

// the wall this library was generated for (from the jaxbc wall model)
#define JAXBC_WALL_MU ${mu}
#define JAXBC_WALL_E_W ${e_w}

namespace Foam
{
namespace jaxbc
{

//- How the specularity coefficient is chosen: "jaxbc" (the wall model, default)
//  or "constant" (the entry specularityCoefficient, as OpenFOAM's own condition)
inline bool readModel(const dictionary& dict, scalar& constantPhi)
{
    const word model(dict.lookupOrDefault<word>("specularityModel", "jaxbc"));
    if (model != "jaxbc" && model != "constant")
    {
        FatalIOErrorInFunction(dict)
            << "specularityModel must be jaxbc or constant, not " << model
            << exit(FatalIOError);
    }
    const bool useModel = (model == "jaxbc");
    constantPhi = 0;
    if (!useModel || dict.found("specularityCoefficient"))
    {
        constantPhi = dimensionedScalar("specularityCoefficient", dimless, dict).value();
        if (constantPhi < 0 || constantPhi > 1)
        {
            FatalIOErrorInFunction(dict)
                << "The specularity coefficient has to be between 0 and 1"
                << exit(FatalIOError);
        }
    }
    return useModel;
}

//- phi per face: the wall model at the face's tangential slip |(I - n n) U| (the wall is at
//  rest, as in partialSlip) and its granular temperature max(Theta, 0); the inputs are kept
//  in slip and theta so that they can be written with phi
inline void faceSpecularity
(
    const fvPatch& p,
    const vectorField& Uf,
    const scalarField& Thetaf,
    scalarField& slip,
    scalarField& theta,
    scalarField& phi
)
{
    const vectorField nf(p.nf());
    slip.setSize(p.size());
    theta.setSize(p.size());
    phi.setSize(p.size());
    forAll(phi, facei)
    {
        const vector Ut(Uf[facei] - (nf[facei] & Uf[facei])*nf[facei]);
        slip[facei] = mag(Ut);
        theta[facei] = max(Thetaf[facei], scalar(0));
        phi[facei] = jaxbc_phip(slip[facei], theta[facei]);
        if (!std::isfinite(phi[facei]))
        {
            FatalErrorInFunction
                << "jaxbc_phip gave " << phi[facei] << " on patch " << p.name()
                << " face " << facei << " (slip " << slip[facei] << ", Theta "
                << theta[facei] << ")" << exit(FatalError);
        }
    }
}

//- The entries written with writeSpecularity yes
inline void writeSpecularity
(
    Ostream& os,
    const scalarField& slip,
    const scalarField& theta,
    const scalarField& phi
)
{
    phi.writeEntry("specularity", os);
    slip.writeEntry("specularitySlip", os);
    theta.writeEntry("specularityTheta", os);
}

} // End namespace jaxbc
} // End namespace Foam

#endif
