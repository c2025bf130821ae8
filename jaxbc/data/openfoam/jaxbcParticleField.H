${banner}
#ifndef ${class}_H
#define ${class}_H

#include "${base_header}"

namespace Foam
{

//- ${upstream} with phi from the jaxbc wall model, per face
class ${class}
:
    public ${base}
{
    // Private data

${members}        //- true: phi from jaxbc_phip; false: the constant specularityCoefficient
        bool useModel_;

        //- specularityCoefficient (used when useModel_ is false)
        scalar constantPhi_;

        //- write phi and its inputs with the field
        Switch writeSpecularity_;

        //- phi and its inputs at the last update
        scalarField slip_, theta_, phi_;


public:

    //- Runtime type information
    TypeName("${name}");


    // Constructors

        ${class}
        (
            const fvPatch&,
            const DimensionedField<${type}, volMesh>&
        );

        ${class}
        (
            const fvPatch&,
            const DimensionedField<${type}, volMesh>&,
            const dictionary&
        );

        ${class}
        (
            const ${class}&,
            const fvPatch&,
            const DimensionedField<${type}, volMesh>&,
            const fvPatchFieldMapper&
        );

        ${class}
        (
            const ${class}&
        );

        virtual tmp<${patch_field}> clone() const
        {
            return tmp<${patch_field}>
            (
                new ${class}(*this)
            );
        }

        ${class}
        (
            const ${class}&,
            const DimensionedField<${type}, volMesh>&
        );

        virtual tmp<${patch_field}> clone
        (
            const DimensionedField<${type}, volMesh>& iF
        ) const
        {
            return tmp<${patch_field}>
            (
                new ${class}(*this, iF)
            );
        }


    // Member functions

        virtual void autoMap(const fvPatchFieldMapper&);

        virtual void rmap(const ${patch_field}&, const labelList&);

        virtual void updateCoeffs();

        virtual void write(Ostream&) const;
};

} // End namespace Foam

#endif
