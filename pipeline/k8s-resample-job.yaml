# Resamples a library of clips to 30 fps as a Kubernetes Indexed Job: pod I of 4 runs shard I/4 of
# pipeline/batch-resample.yaml (keep `completions` and the N of --shard equal). Every pod mounts
# one shared volume at /data holding pipeline/ (a copy of this folder), clips/ and out/; use a
# ReadWriteMany claim (NFS, CephFS...). The image only needs skelpipe on its PATH.
#
#   kubectl apply -f pipeline/k8s-resample-job.yaml
#   kubectl wait --for=condition=complete job/skelpipe-resample --timeout=1h
#
# Re-applying (after `kubectl delete job skelpipe-resample`) skips every output already up to date.
apiVersion: batch/v1
kind: Job
metadata:
  name: skelpipe-resample
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 4
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: resample
          image: registry.example.com/skelpipe:0.1.0   # yours: any image with skelpipe installed
          workingDir: /data
          command:
            - sh
            - -c
            - skelpipe run pipeline/batch-resample.yaml --input clips --output 'out/{stem}.glb' -j 1 --shard "$JOB_COMPLETION_INDEX/4"
          resources:
            requests: { cpu: "1" }   # -j 1: one file at a time per pod
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: skelpipe-data
