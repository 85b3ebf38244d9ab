# sdm-from-mask end to end: the NRRD it writes keeps the input grid (sizes, spacing, origin),
# --raw and stdout work, and bad input gives exit 1, one stderr line, no output file.
set(SDM_FROM_MASK $<TARGET_FILE:sdm-from-mask>)
add_test(NAME sdm_from_mask_cli COMMAND sh ${ISOTET_CLI_SCRIPTS}/sdm_from_mask_cli.sh ${SDM_FROM_MASK})
# The MNI152 brain mask (182x218x182, label 1): converts, keeps the grid. About 15 s of CPU.
# Skipped (exit 77) where ../shared/data is absent, as in a fresh clone.
add_test(NAME sdm_from_mask_brain COMMAND sh -c
  "test -r '${ISOTET_SHARED_DATA}/brain/fsl_mni152/MNI152_T1_1mm_brain_mask.nii.gz' || { echo 'skipped: ${ISOTET_SHARED_DATA}/brain/fsl_mni152 is missing'; exit 77; }; out=$(mktemp -d) && '${SDM_FROM_MASK}' -q '${ISOTET_SHARED_DATA}/brain/fsl_mni152/MNI152_T1_1mm_brain_mask.nii.gz' --label 1 -o \"$out/brain.nrrd\" && sed -n '1,/^$/p' \"$out/brain.nrrd\"; echo \"[exit $?]\"; rm -rf \"$out\"")
set_tests_properties(sdm_from_mask_brain PROPERTIES LABELS long SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION
  "type: float\n.*sizes: 182 218 182\n.*\\[exit 0\\]")
