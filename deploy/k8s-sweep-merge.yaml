# The merge step of deploy/k8s-sweep-job.yaml: apply it once that Job is complete.
apiVersion: batch/v1
kind: Job
metadata:
  name: hydrohil-sweep-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.invalid/hydrohil:0.1.0
          workingDir: /hydrohil
          command: ["sh", "-c"]
          args:
            - >-
              exec hydrohil sweep merge $(seq -f /out/fig9-mc/shard-%g 0 63)
              --out /out/fig9-mc/merged
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: sweep-out }
