${banner}
#include "jaxbcParticleThetaFvPatchScalarField.H"
#include "jaxbcSpecularity.H"
#include "addToRunTimeSelectionTable.H"
#include "twoPhaseSystem.H"

namespace Foam
{
    makePatchTypeField
    (
        fvPatchScalarField,
        jaxbcParticleThetaFvPatchScalarField
    );
}


Foam::jaxbcParticleThetaFvPatchScalarField::jaxbcParticleThetaFvPatchScalarField
(
    const fvPatch& p,
    const DimensionedField<scalar, volMesh>& iF
)
:
    mixedFvPatchScalarField(p, iF),
    restitutionCoefficient_("restitutionCoefficient", dimless, Zero),
    useModel_(true),
    constantPhi_(0),
    writeSpecularity_(false)
{}


Foam::jaxbcParticleThetaFvPatchScalarField::jaxbcParticleThetaFvPatchScalarField
(
    const jaxbcParticleThetaFvPatchScalarField& ptf,
    const fvPatch& p,
    const DimensionedField<scalar, volMesh>& iF,
    const fvPatchFieldMapper& mapper
)
:
    mixedFvPatchScalarField(ptf, p, iF, mapper),
    restitutionCoefficient_(ptf.restitutionCoefficient_),
    useModel_(ptf.useModel_),
    constantPhi_(ptf.constantPhi_),
    writeSpecularity_(ptf.writeSpecularity_)
{}


Foam::jaxbcParticleThetaFvPatchScalarField::jaxbcParticleThetaFvPatchScalarField
(
    const fvPatch& p,
    const DimensionedField<scalar, volMesh>& iF,
    const dictionary& dict
)
:
    mixedFvPatchScalarField(p, iF),
    restitutionCoefficient_("restitutionCoefficient", dimless, dict),
    useModel_(jaxbc::readModel(dict, constantPhi_)),
    writeSpecularity_(dict.lookupOrDefault<Switch>("writeSpecularity", false))
{
    if
    (
        (restitutionCoefficient_.value() < 0)
     || (restitutionCoefficient_.value() > 1)
    )
    {
        FatalErrorInFunction
            << "The restitution coefficient has to be between 0 and 1"
            << abort(FatalError);
    }

    if (useModel_ && mag(restitutionCoefficient_.value() - JAXBC_WALL_E_W) > 1e-12)
    {
        WarningInFunction
            << "restitutionCoefficient " << restitutionCoefficient_.value()
            << " on patch " << p.name() << " differs from the e_w = "
            << JAXBC_WALL_E_W << " of the jaxbc wall model" << endl;
    }

    fvPatchScalarField::operator=
    (
        scalarField("value", dict, p.size())
    );
}


Foam::jaxbcParticleThetaFvPatchScalarField::jaxbcParticleThetaFvPatchScalarField
(
    const jaxbcParticleThetaFvPatchScalarField& ptf
)
:
    mixedFvPatchScalarField(ptf),
    restitutionCoefficient_(ptf.restitutionCoefficient_),
    useModel_(ptf.useModel_),
    constantPhi_(ptf.constantPhi_),
    writeSpecularity_(ptf.writeSpecularity_),
    slip_(ptf.slip_),
    theta_(ptf.theta_),
    phi_(ptf.phi_)
{}


Foam::jaxbcParticleThetaFvPatchScalarField::jaxbcParticleThetaFvPatchScalarField
(
    const jaxbcParticleThetaFvPatchScalarField& ptf,
    const DimensionedField<scalar, volMesh>& iF
)
:
    mixedFvPatchScalarField(ptf, iF),
    restitutionCoefficient_(ptf.restitutionCoefficient_),
    useModel_(ptf.useModel_),
    constantPhi_(ptf.constantPhi_),
    writeSpecularity_(ptf.writeSpecularity_),
    slip_(ptf.slip_),
    theta_(ptf.theta_),
    phi_(ptf.phi_)
{}


void Foam::jaxbcParticleThetaFvPatchScalarField::autoMap
(
    const fvPatchFieldMapper& m
)
{
    mixedFvPatchScalarField::autoMap(m);
    slip_.clear();
    theta_.clear();
    phi_.clear();
}


void Foam::jaxbcParticleThetaFvPatchScalarField::rmap
(
    const fvPatchScalarField& ptf,
    const labelList& addr
)
{
    mixedFvPatchScalarField::rmap(ptf, addr);
    slip_.clear();
    theta_.clear();
    phi_.clear();
}


void Foam::jaxbcParticleThetaFvPatchScalarField::updateCoeffs()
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

    const fvPatchVectorField& U
    (
        patch().lookupPatchField<volVectorField, vector>
        (
            IOobject::groupName("U", phased.name())
        )
    );

    const fvPatchScalarField& gs0
    (
        patch().lookupPatchField<volScalarField, scalar>
        (
            IOobject::groupName("gs0", phased.name())
        )
    );

    const fvPatchScalarField& kappa
    (
        patch().lookupPatchField<volScalarField, scalar>
        (
            IOobject::groupName("kappa", phased.name())
        )
    );

    const scalarField Theta(patchInternalField());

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

    // the specularity coefficient per face, from the face values of U and Theta
    if (useModel_)
    {
        jaxbc::faceSpecularity(patch(), U, *this, slip_, theta_, phi_);
    }
    else
    {
        phi_ = scalarField(patch().size(), constantPhi_);
    }

    // calculate the reference value and the value fraction (as JohnsonJacksonParticleTheta)
    if (restitutionCoefficient_.value() != 1.0)
    {
        this->refValue() =
            (2.0/3.0)
           *phi_
           *magSqr(U)
           /(scalar(1) - sqr(restitutionCoefficient_.value()));

        this->refGrad() = 0.0;

        scalarField c
        (
             constant::mathematical::pi
            *alpha
            *gs0
            *(scalar(1) - sqr(restitutionCoefficient_.value()))
            *sqrt(3*Theta)
            /max(4*kappa*alphaMax.value(), SMALL)
        );

        this->valueFraction() = c/(c + patch().deltaCoeffs());
    }

    // for a restitution coefficient of 1, the boundary degenerates to a fixed
    // gradient condition
    else
    {
        this->refValue() = 0.0;

        this->refGrad() =
            pos0(alpha - SMALL)
           *constant::mathematical::pi
           *phi_
           *alpha
           *gs0
           *sqrt(3*Theta)
           *magSqr(U)
           /max(6*kappa*alphaMax.value(), SMALL);

        this->valueFraction() = 0;
    }

    mixedFvPatchScalarField::updateCoeffs();
}


void Foam::jaxbcParticleThetaFvPatchScalarField::write
(
    Ostream& os
) const
{
    fvPatchScalarField::write(os);
    os.writeEntry("restitutionCoefficient", restitutionCoefficient_);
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
