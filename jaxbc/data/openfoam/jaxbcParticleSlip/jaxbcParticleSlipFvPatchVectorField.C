${banner}
#include "jaxbcParticleSlipFvPatchVectorField.H"
#include "jaxbcSpecularity.H"
#include "addToRunTimeSelectionTable.H"
#include "twoPhaseSystem.H"

namespace Foam
{
    makePatchTypeField
    (
        fvPatchVectorField,
        jaxbcParticleSlipFvPatchVectorField
    );
}


Foam::jaxbcParticleSlipFvPatchVectorField::jaxbcParticleSlipFvPatchVectorField
(
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF
)
:
    partialSlipFvPatchVectorField(p, iF),
    useModel_(true),
    constantPhi_(0),
    writeSpecularity_(false)
{
    // OpenFOAM v1912's partialSlip leaves refValue uninitialised here: the wall is at rest
    refValue() = Zero;
}


Foam::jaxbcParticleSlipFvPatchVectorField::jaxbcParticleSlipFvPatchVectorField
(
    const jaxbcParticleSlipFvPatchVectorField& ptf,
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF,
    const fvPatchFieldMapper& mapper
)
:
    partialSlipFvPatchVectorField(ptf, p, iF, mapper),
    useModel_(ptf.useModel_),
    constantPhi_(ptf.constantPhi_),
    writeSpecularity_(ptf.writeSpecularity_)
{}


Foam::jaxbcParticleSlipFvPatchVectorField::jaxbcParticleSlipFvPatchVectorField
(
    const fvPatch& p,
    const DimensionedField<vector, volMesh>& iF,
    const dictionary& dict
)
:
    partialSlipFvPatchVectorField(p, iF),
    useModel_(jaxbc::readModel(dict, constantPhi_)),
    writeSpecularity_(dict.lookupOrDefault<Switch>("writeSpecularity", false))
{
    refValue() = Zero;

    fvPatchVectorField::operator=
    (
        vectorField("value", dict, p.size())
    );
}


Foam::jaxbcParticleSlipFvPatchVectorField::jaxbcParticleSlipFvPatchVectorField
(
    const jaxbcParticleSlipFvPatchVectorField& ptf
)
:
    partialSlipFvPatchVectorField(ptf),
    useModel_(ptf.useModel_),
    constantPhi_(ptf.constantPhi_),
    writeSpecularity_(ptf.writeSpecularity_),
    slip_(ptf.slip_),
    theta_(ptf.theta_),
    phi_(ptf.phi_)
{}


Foam::jaxbcParticleSlipFvPatchVectorField::jaxbcParticleSlipFvPatchVectorField
(
    const jaxbcParticleSlipFvPatchVectorField& ptf,
    const DimensionedField<vector, volMesh>& iF
)
:
    partialSlipFvPatchVectorField(ptf, iF),
    useModel_(ptf.useModel_),
    constantPhi_(ptf.constantPhi_),
    writeSpecularity_(ptf.writeSpecularity_),
    slip_(ptf.slip_),
    theta_(ptf.theta_),
    phi_(ptf.phi_)
{}


void Foam::jaxbcParticleSlipFvPatchVectorField::autoMap
(
    const fvPatchFieldMapper& m
)
{
    partialSlipFvPatchVectorField::autoMap(m);
    // recomputed at the next update
    slip_.clear();
    theta_.clear();
    phi_.clear();
}


void Foam::jaxbcParticleSlipFvPatchVectorField::rmap
(
    const fvPatchVectorField& ptf,
    const labelList& addr
)
{
    partialSlipFvPatchVectorField::rmap(ptf, addr);
    slip_.clear();
    theta_.clear();
    phi_.clear();
}


void Foam::jaxbcParticleSlipFvPatchVectorField::updateCoeffs()
{
    if (updated())
    {
        return;
    }

    // lookup the fluid model and the phase
    const twoPhaseSystem& fluid = db().lookupObject<twoPhaseSystem>
    (
        "phaseProperties"
    );

    const phaseModel& phased
    (
        fluid.phase1().name() == internalField().group()
      ? fluid.phase1()
      : fluid.phase2()
    );

    // lookup all the fields on this patch
    const fvPatchScalarField& alpha
    (
        patch().lookupPatchField<volScalarField, scalar>
        (
            phased.volScalarField::name()
        )
    );

    const fvPatchScalarField& gs0
    (
        patch().lookupPatchField<volScalarField, scalar>
        (
            IOobject::groupName("gs0", phased.name())
        )
    );

    const scalarField nu
    (
        patch().lookupPatchField<volScalarField, scalar>
        (
            IOobject::groupName("nut", phased.name())
        )
    );

    const scalarField nuFric
    (
        patch().lookupPatchField<volScalarField, scalar>
        (
            IOobject::groupName("nuFric", phased.name())
        )
    );

    word ThetaName(IOobject::groupName("Theta", phased.name()));

    const bool foundTheta(db().foundObject<volScalarField>(ThetaName));

    const fvPatchScalarField& Theta
    (
        foundTheta
      ? patch().lookupPatchField<volScalarField, scalar>(ThetaName)
      : alpha
    );

    // lookup the packed volume fraction
    dimensionedScalar alphaMax
    (
        "alphaMax",
        dimless,
        db()
       .lookupObject<IOdictionary>
        (
            IOobject::groupName("turbulenceProperties", phased.name())
        )
       .subDict("RAS")
       .subDict("kineticTheoryCoeffs")
    );

    // the specularity coefficient per face
    if (useModel_)
    {
        if (!foundTheta)
        {
            FatalErrorInFunction
                << "jaxbcParticleSlip needs the granular temperature " << ThetaName
                << " (a kinetic-theory model)" << exit(FatalError);
        }
        jaxbc::faceSpecularity(patch(), *this, Theta, slip_, theta_, phi_);
    }
    else
    {
        phi_ = scalarField(patch().size(), constantPhi_);
    }

    // calculate the slip value fraction (as JohnsonJacksonParticleSlip)
    scalarField c
    (
        constant::mathematical::pi
       *alpha
       *gs0
       *phi_
       *sqrt(3*Theta)
       /max(6*(nu - nuFric)*alphaMax.value(), SMALL)
    );

    this->valueFraction() = c/(c + patch().deltaCoeffs());

    partialSlipFvPatchVectorField::updateCoeffs();
}


void Foam::jaxbcParticleSlipFvPatchVectorField::write
(
    Ostream& os
) const
{
    fvPatchVectorField::write(os);
    os.writeEntry("specularityModel", word(useModel_ ? "jaxbc" : "constant"));
    if (!useModel_ || constantPhi_ != 0)
    {
        os.writeEntry("specularityCoefficient", constantPhi_);
    }
    os.writeEntry("writeSpecularity", writeSpecularity_);
    if (writeSpecularity_ && useModel_ && phi_.size() == patch().size())
    {
        jaxbc::writeSpecularity(os, slip_, theta_, phi_);
    }
    writeEntry("value", os);
}
